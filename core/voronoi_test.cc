#include "core/voronoi.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace vorex {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

constexpr double kAreaTolerance = 1e-6;  // [m^2]
const WorldBox kBox{{-2.0, -1.0}, {8.0, 5.0}};

// Sample points on a regular grid over "box", including its boundary.
std::vector<Point2> SamplePoints(WorldBox box, int per_axis) {
  std::vector<Point2> points;
  for (int i = 0; i <= per_axis; ++i) {
    for (int j = 0; j <= per_axis; ++j) {
      points.push_back({box.min.x + (box.max.x - box.min.x) * i / per_axis,
                        box.min.y + (box.max.y - box.min.y) * j / per_axis});
    }
  }
  return points;
}

double TotalArea(const std::vector<VoronoiCell>& cells) {
  double area = 0.0;
  for (const VoronoiCell& c : cells) area += c.polygon.Area();
  return area;
}

bool IsCounterClockwiseConvex(const Polygon& polygon) {
  const std::vector<Point2>& v = polygon.vertices;
  for (size_t k = 0; k < v.size(); ++k) {
    const Point2 a = v[k];
    const Point2 b = v[(k + 1) % v.size()];
    const Point2 c = v[(k + 2) % v.size()];
    const double cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
    if (cross < -1e-9) return false;
  }
  return true;
}

// Every sample point lies in at least one cell, and only in cells of robots nearest to it; a
// point clearly nearer one robot than every other lies in exactly that robot's cell.
void ExpectCellsTileByNearestRobot(const std::vector<Point2>& robots,
                                   const std::vector<VoronoiCell>& cells, WorldBox box) {
  ASSERT_EQ(cells.size(), robots.size());
  EXPECT_NEAR(TotalArea(cells), box.Area(), kAreaTolerance);
  for (const VoronoiCell& c : cells) {
    EXPECT_TRUE(IsCounterClockwiseConvex(c.polygon)) << "robot " << c.robot;
  }
  for (const Point2 q : SamplePoints(box, 40)) {
    double nearest = std::numeric_limits<double>::infinity();
    double second = std::numeric_limits<double>::infinity();
    for (const Point2 p : robots) {
      const double d = Distance(p, q);
      if (d < nearest) {
        second = nearest;
        nearest = d;
      } else if (d < second) {
        second = d;
      }
    }
    int containing = 0;
    for (const VoronoiCell& c : cells) {
      if (!c.polygon.Contains(q)) continue;
      ++containing;
      EXPECT_NEAR(Distance(robots[c.robot], q), nearest, 1e-7)
          << "(" << q.x << ", " << q.y << ") in the cell of robot " << c.robot;
    }
    EXPECT_GE(containing, 1) << "(" << q.x << ", " << q.y << ") in no cell";
    if (second - nearest > 1e-6) {
      EXPECT_EQ(containing, 1) << "(" << q.x << ", " << q.y << ")";
    }
  }
}

std::vector<Point2> RandomRobots(int count, WorldBox box, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(box.min.x, box.max.x);
  std::uniform_real_distribution<double> y(box.min.y, box.max.y);
  std::vector<Point2> robots;
  for (int i = 0; i < count; ++i) robots.push_back({x(rng), y(rng)});
  return robots;
}

// Delaunay adjacency by definition, for points in general position: i and j are adjacent when
// some circle through both has no point strictly inside it (checked on the circles through i,
// j and a third point, and on the "circle of infinite radius": a convex hull edge).
std::vector<std::vector<int>> BruteForceDelaunayNeighbours(const std::vector<Point2>& p) {
  const int n = static_cast<int>(p.size());
  auto orient = [](Point2 a, Point2 b, Point2 c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  };
  std::vector<std::vector<int>> neighbours(n);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      bool adjacent = false;
      int left = 0;
      int right = 0;
      for (int k = 0; k < n; ++k) {
        if (k == i || k == j) continue;
        (orient(p[i], p[j], p[k]) > 0 ? left : right)++;
      }
      if (left == 0 || right == 0) adjacent = true;
      for (int k = 0; k < n && !adjacent; ++k) {
        if (k == i || k == j) continue;
        const Point2 a = p[i];
        const Point2 b = p[j];
        const Point2 c = p[k];
        const double d = 2.0 * orient(a, b, c);
        if (d == 0.0) continue;
        const double a2 = Dot(a, a);
        const double b2 = Dot(b, b);
        const double c2 = Dot(c, c);
        const Point2 centre{(a2 * (b.y - c.y) + b2 * (c.y - a.y) + c2 * (a.y - b.y)) / d,
                            (a2 * (c.x - b.x) + b2 * (a.x - c.x) + c2 * (b.x - a.x)) / d};
        const double radius = Distance(centre, a);
        bool empty = true;
        for (int l = 0; l < n; ++l) {
          if (l != i && l != j && l != k && Distance(centre, p[l]) < radius - 1e-9) empty = false;
        }
        adjacent = empty;
      }
      if (adjacent) {
        neighbours[i].push_back(j);
        neighbours[j].push_back(i);
      }
    }
  }
  for (auto& v : neighbours) std::sort(v.begin(), v.end());
  return neighbours;
}

TEST(PolygonTest, ContainsIncludesTheBoundaryAndAreaIsTheShoelace) {
  const Polygon square{{{0, 0}, {2, 0}, {2, 2}, {0, 2}}};
  EXPECT_DOUBLE_EQ(square.Area(), 4.0);
  EXPECT_TRUE(square.Contains({1, 1}));
  EXPECT_TRUE(square.Contains({0, 1}));
  EXPECT_TRUE(square.Contains({2, 2}));
  EXPECT_FALSE(square.Contains({2.001, 1}));
  EXPECT_FALSE(square.Contains({std::nan(""), 1}));
  EXPECT_FALSE(Polygon{}.Contains({0, 0}));
  EXPECT_EQ(Polygon{}.Area(), 0.0);
}

TEST(EuclideanVoronoiTest, NoRobotsGiveNoCells) {
  EXPECT_THAT(EuclideanVoronoi({}, kBox), IsEmpty());
}

TEST(EuclideanVoronoiTest, OneRobotOwnsTheWholeBox) {
  const std::vector<Point2> robots = {{1.0, 2.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0].robot, 0);
  EXPECT_THAT(cells[0].neighbours, IsEmpty());
  EXPECT_NEAR(cells[0].polygon.Area(), kBox.Area(), kAreaTolerance);
  for (const Point2 q : SamplePoints(kBox, 10)) EXPECT_EQ(CellOwner(cells, q), 0);
  EXPECT_EQ(CellOwner(cells, {100.0, 0.0}), -1);
}

TEST(EuclideanVoronoiTest, TwoRobotsAreSplitByThePerpendicularBisector) {
  const std::vector<Point2> robots = {{0.0, 1.0}, {4.0, 3.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_THAT(cells[0].neighbours, ElementsAre(1));
  EXPECT_THAT(cells[1].neighbours, ElementsAre(0));
  ExpectCellsTileByNearestRobot(robots, cells, kBox);
  // Every vertex of either cell that is not a box corner lies on the bisector.
  for (const VoronoiCell& c : cells) {
    for (const Point2 v : c.polygon.vertices) {
      const bool on_box_corner =
          (v.x == kBox.min.x || v.x == kBox.max.x) && (v.y == kBox.min.y || v.y == kBox.max.y);
      if (!on_box_corner) {
        EXPECT_NEAR(Distance(v, robots[0]), Distance(v, robots[1]), 1e-9);
      }
    }
  }
  EXPECT_EQ(CellOwner(cells, {-1.0, 0.0}), 0);
  EXPECT_EQ(CellOwner(cells, {7.0, 4.0}), 1);
}

TEST(EuclideanVoronoiTest, ThreeSeededRandomRobotsTileTheBoxByNearestRobot) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const std::vector<Point2> robots = RandomRobots(3, kBox, seed);
    ExpectCellsTileByNearestRobot(robots, EuclideanVoronoi(robots, kBox), kBox);
  }
}

TEST(EuclideanVoronoiTest, FiveSeededRandomRobotsTileTheBoxByNearestRobot) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const std::vector<Point2> robots = RandomRobots(5, kBox, seed);
    const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
    ExpectCellsTileByNearestRobot(robots, cells, kBox);
    const std::vector<std::vector<int>> expected = BruteForceDelaunayNeighbours(robots);
    for (size_t i = 0; i < robots.size(); ++i) EXPECT_EQ(cells[i].neighbours, expected[i]);
  }
}

TEST(EuclideanVoronoiTest, NeighbourSetsEqualBruteForceDelaunayAdjacency) {
  // A known configuration in general position: a centre robot surrounded by five, one far off.
  const std::vector<Point2> robots = {{3.0, 2.0}, {5.1, 2.2},  {3.9, 4.3}, {1.2, 3.6},
                                      {1.4, 0.3}, {4.6, -0.4}, {7.7, 4.8}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  const std::vector<std::vector<int>> expected = BruteForceDelaunayNeighbours(robots);
  ASSERT_EQ(cells.size(), robots.size());
  for (size_t i = 0; i < robots.size(); ++i) {
    EXPECT_EQ(cells[i].neighbours, expected[i]) << "robot " << i;
  }
  // The centre robot is surrounded, so its neighbours are the five around it.
  EXPECT_THAT(cells[0].neighbours, ElementsAre(1, 2, 3, 4, 5));
  ExpectCellsTileByNearestRobot(robots, cells, kBox);
}

TEST(EuclideanVoronoiTest, CollinearRobotsNeighbourOnlyAdjacentOnesOnTheLine) {
  // Given out of order along the line y = x / 2 + 1.
  const std::vector<Point2> robots = {{4.0, 3.0}, {0.0, 1.0}, {2.0, 2.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  ASSERT_EQ(cells.size(), 3u);
  EXPECT_THAT(cells[1].neighbours, ElementsAre(2));
  EXPECT_THAT(cells[2].neighbours, ElementsAre(0, 1));
  EXPECT_THAT(cells[0].neighbours, ElementsAre(2));
  ExpectCellsTileByNearestRobot(robots, cells, kBox);
}

TEST(EuclideanVoronoiTest, CoincidentRobotsLeaveTheCellToTheLowerIndex) {
  const std::vector<Point2> robots = {{6.0, 1.0}, {1.0, 1.0}, {6.0, 1.0}, {1.0, 1.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  ASSERT_EQ(cells.size(), 4u);
  EXPECT_THAT(cells[0].neighbours, ElementsAre(1));
  EXPECT_THAT(cells[1].neighbours, ElementsAre(0));
  EXPECT_TRUE(cells[2].polygon.empty());
  EXPECT_TRUE(cells[3].polygon.empty());
  EXPECT_THAT(cells[2].neighbours, IsEmpty());
  EXPECT_THAT(cells[3].neighbours, IsEmpty());
  EXPECT_NEAR(cells[0].polygon.Area() + cells[1].polygon.Area(), kBox.Area(), kAreaTolerance);
  EXPECT_NEAR(cells[0].polygon.Area(), 4.5 * 6.0, kAreaTolerance);  // bisector at x = 3.5
  EXPECT_EQ(CellOwner(cells, {7.0, 4.0}), 0);
}

TEST(EuclideanVoronoiTest, AllRobotsAtOnePointGiveTheFirstTheWholeBox) {
  const std::vector<Point2> robots = {{2.0, 2.0}, {2.0, 2.0}, {2.0, 2.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  ASSERT_EQ(cells.size(), 3u);
  EXPECT_NEAR(cells[0].polygon.Area(), kBox.Area(), kAreaTolerance);
  EXPECT_TRUE(cells[1].polygon.empty());
  EXPECT_TRUE(cells[2].polygon.empty());
}

TEST(EuclideanVoronoiTest, RobotsOutsideTheBoxStillTileIt) {
  // Robot 2 is far outside; its clipped cell is empty. Robot 1 is just outside and still owns
  // the part of the box nearest to it.
  const std::vector<Point2> robots = {{1.0, 2.0}, {9.0, 2.0}, {-40.0, 30.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  ASSERT_EQ(cells.size(), 3u);
  EXPECT_GT(cells[1].polygon.Area(), 0.0);
  EXPECT_TRUE(cells[2].polygon.empty());
  EXPECT_FALSE(cells[2].neighbours.empty());
  ExpectCellsTileByNearestRobot(robots, cells, kBox);
}

TEST(EuclideanVoronoiTest, AllRobotsOutsideTheBoxStillTileIt) {
  const std::vector<Point2> robots = {{-5.0, -5.0}, {20.0, 2.0}, {3.0, 40.0}};
  ExpectCellsTileByNearestRobot(robots, EuclideanVoronoi(robots, kBox), kBox);
}

TEST(EuclideanVoronoiTest, NonFiniteRobotsAreAbsent) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Point2> robots = {{nan, 1.0}, {1.0, 1.0}, {1.0, inf}, {5.0, 1.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, kBox);
  ASSERT_EQ(cells.size(), 4u);
  EXPECT_TRUE(cells[0].polygon.empty());
  EXPECT_TRUE(cells[2].polygon.empty());
  EXPECT_THAT(cells[0].neighbours, IsEmpty());
  EXPECT_THAT(cells[1].neighbours, ElementsAre(3));
  EXPECT_THAT(cells[3].neighbours, ElementsAre(1));
  EXPECT_NEAR(cells[1].polygon.Area() + cells[3].polygon.Area(), kBox.Area(), kAreaTolerance);
  EXPECT_EQ(CellOwner(cells, {nan, nan}), -1);
}

TEST(EuclideanVoronoiTest, NearlyCoincidentAndFarAwayRobotsDoNotBreakTheTiling) {
  const std::vector<Point2> close = {{1.0, 1.0}, {1.0 + 1e-12, 1.0}, {4.0, 3.0}};
  ExpectCellsTileByNearestRobot(close, EuclideanVoronoi(close, kBox), kBox);
  // Coordinates whose squares and differences overflow still give exact-enough bisectors.
  const std::vector<Point2> far = {{1.0, 1.0}, {1e300, -1e300}, {-1e300, 1e300}};
  ExpectCellsTileByNearestRobot(far, EuclideanVoronoi(far, kBox), kBox);
}

TEST(EuclideanVoronoiTest, EmptyBoundsGiveEmptyCells) {
  const std::vector<Point2> robots = {{1.0, 1.0}, {2.0, 3.0}};
  const std::vector<VoronoiCell> cells = EuclideanVoronoi(robots, WorldBox{{5.0, 5.0}, {1.0, 1.0}});
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_TRUE(cells[0].polygon.empty());
  EXPECT_TRUE(cells[1].polygon.empty());
  EXPECT_THAT(cells[0].neighbours, ElementsAre(1));
}

TEST(EuclideanVoronoiTest, BoundsOfAGridIsItsWorldRectangle) {
  const GridGeometry geometry(0.05, {-1.0, 2.0}, {40, 20});
  const WorldBox box = BoundsOf(geometry);
  EXPECT_EQ(box.min, (Point2{-1.0, 2.0}));
  EXPECT_NEAR(box.max.x, 1.0, 1e-12);
  EXPECT_NEAR(box.max.y, 3.0, 1e-12);
}

// Two rooms side by side, 0.1 m cells: x in [0, 4) m, y in [0, 2) m; a wall at column 20
// (x in [2.0, 2.1)) with a door in rows 16..18 (y in [1.6, 1.9)).
Costmap TwoRoomsWithADoor() {
  const GridGeometry geometry(0.1, {0.0, 0.0}, {40, 20});
  std::vector<uint8_t> cost(static_cast<size_t>(geometry.cell_count()), Costmap::kFree);
  for (int y = 0; y < 20; ++y) {
    if (y >= 16 && y <= 18) continue;
    cost[geometry.IndexOf({20, y})] = Costmap::kLethal;
  }
  return Costmap(geometry, std::move(cost));
}

TEST(GeodesicVoronoiTest, ARobotAcrossAWallDoesNotOwnTheRoomBehindIt) {
  const Costmap costmap = TwoRoomsWithADoor();
  // Robot 0 deep in the left room, robot 1 just across the wall from the left room's right
  // side, so that those cells are Euclidean-nearer robot 1.
  const std::vector<Point2> robots = {{0.35, 0.35}, {2.35, 0.35}};
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, PlanOptions{});
  EXPECT_TRUE(partition.complete);
  const Point2 behind_wall{1.85, 0.35};
  ASSERT_LT(Distance(behind_wall, robots[1]), Distance(behind_wall, robots[0]));
  EXPECT_EQ(partition.OwnerOf(*costmap.geometry().CellOf(behind_wall)), 0);
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 40; ++x) {
      const Cell c{x, y};
      if (x == 20 && (y < 16 || y > 18)) {
        EXPECT_EQ(partition.OwnerOf(c), -1);
        continue;
      }
      if (y < 8) {
        EXPECT_EQ(partition.OwnerOf(c), x < 20 ? 0 : 1) << x << ", " << y;
      }
    }
  }
  EXPECT_EQ(partition.OwnerOf({-1, 0}), -1);
  EXPECT_EQ(partition.OwnerOf({40, 0}), -1);
}

TEST(GeodesicVoronoiTest, DistancesEqualTheNearestRobotsDistanceField) {
  const Costmap costmap = TwoRoomsWithADoor();
  const std::vector<Point2> robots = {{0.35, 0.35}, {2.35, 0.35}, {3.55, 1.75}};
  const PlanOptions options;
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, options);
  std::vector<DistanceField> fields;
  for (const Point2 p : robots) {
    fields.push_back(ComputeDistanceField(costmap, *costmap.geometry().CellOf(p), options));
  }
  const GridGeometry& geometry = costmap.geometry();
  for (int64_t i = 0; i < geometry.cell_count(); ++i) {
    const Cell c = geometry.CellAt(i);
    float best = std::numeric_limits<float>::infinity();
    for (const DistanceField& f : fields) best = std::min(best, f.At(c));
    if (!std::isfinite(best)) {
      EXPECT_EQ(partition.owner[i], -1);
      continue;
    }
    EXPECT_NEAR(partition.distance[i], best, 1e-4);
    ASSERT_GE(partition.owner[i], 0);
    EXPECT_NEAR(fields[partition.owner[i]].At(c), best, 1e-4);
  }
}

TEST(GeodesicVoronoiTest, EqualPathCostsGoToTheLowerRobotIndex) {
  const GridGeometry geometry(0.1, {0.0, 0.0}, {11, 1});
  const Costmap costmap(geometry, std::vector<uint8_t>(11, Costmap::kFree));
  // Robots at columns 2 and 8: column 5 is equally far from both.
  const std::vector<Point2> robots = {{0.85, 0.05}, {0.25, 0.05}};
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, PlanOptions{});
  EXPECT_EQ(partition.OwnerOf({5, 0}), 0);
  EXPECT_EQ(partition.OwnerOf({4, 0}), 1);
  EXPECT_EQ(partition.OwnerOf({6, 0}), 0);
  // Coincident robots: the lower index owns everything.
  const std::vector<Point2> same = {{0.55, 0.05}, {0.55, 0.05}};
  const GeodesicPartition shared = GeodesicVoronoi(costmap, same, PlanOptions{});
  for (int x = 0; x < 11; ++x) EXPECT_EQ(shared.OwnerOf({x, 0}), 0);
}

TEST(GeodesicVoronoiTest, UnreachableCellsAreOwnedByNobody) {
  // A walled-off pocket in the right room: columns 30..34, rows 5..9 inside a ring of walls.
  Costmap base = TwoRoomsWithADoor();
  std::vector<uint8_t> cost = base.data();
  const GridGeometry& geometry = base.geometry();
  for (int y = 4; y <= 10; ++y) {
    for (int x = 29; x <= 35; ++x) {
      if (x == 29 || x == 35 || y == 4 || y == 10) cost[geometry.IndexOf({x, y})] = 254;
    }
  }
  const Costmap costmap(geometry, std::move(cost));
  const std::vector<Point2> robots = {{0.35, 0.35}};
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, PlanOptions{});
  for (int y = 5; y <= 9; ++y) {
    for (int x = 30; x <= 34; ++x) {
      EXPECT_EQ(partition.OwnerOf({x, y}), -1);
      EXPECT_TRUE(std::isinf(partition.distance[geometry.IndexOf({x, y})]));
    }
  }
  EXPECT_EQ(partition.OwnerOf({38, 1}), 0);  // through the door
}

TEST(GeodesicVoronoiTest, UnknownCellsAreCrossedOnlyWhenAllowed) {
  const GridGeometry geometry(0.1, {0.0, 0.0}, {10, 1});
  std::vector<uint8_t> cost(10, Costmap::kFree);
  cost[5] = Costmap::kNoInformation;
  const Costmap costmap(geometry, std::move(cost));
  const std::vector<Point2> robots = {{0.05, 0.05}};
  PlanOptions options;
  options.allow_unknown = true;
  EXPECT_EQ(GeodesicVoronoi(costmap, robots, options).OwnerOf({9, 0}), 0);
  options.allow_unknown = false;
  EXPECT_EQ(GeodesicVoronoi(costmap, robots, options).OwnerOf({9, 0}), -1);
}

TEST(GeodesicVoronoiTest, BlockedOrOutsideRobotsSeedFromTheNearestFreeCellWithinHalfAMetre) {
  const Costmap costmap = TwoRoomsWithADoor();
  const std::vector<Point2> robots = {
      {2.05, 0.55},  // on the wall: seeds from the free cell beside it
      {-0.3, 1.05},  // 0.3 m outside the map: seeds from the edge cell
      {-2.0, 1.0},   // 2 m outside: owns nothing
      {1e300, 1.0},  // absurdly far: owns nothing, no overflow
      {std::numeric_limits<double>::quiet_NaN(), 1.0},  // absent
  };
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, PlanOptions{});
  EXPECT_EQ(partition.OwnerOf({19, 5}), 0);
  EXPECT_EQ(partition.OwnerOf({21, 5}), 0);
  EXPECT_EQ(partition.OwnerOf({0, 10}), 1);
  // Seeds start at cost 0: robot 0 from (19, 5) (the tie with (21, 5) goes to the lower index).
  EXPECT_EQ(partition.distance[costmap.geometry().IndexOf({19, 5})], 0.0f);
  EXPECT_GT(partition.distance[costmap.geometry().IndexOf({21, 5})], 0.0f);
  EXPECT_EQ(partition.distance[costmap.geometry().IndexOf({0, 10})], 0.0f);
  for (const int owner : partition.owner) EXPECT_TRUE(owner == -1 || owner == 0 || owner == 1);
}

TEST(GeodesicVoronoiTest, NoRobotsOrAnEmptyMapOwnNothing) {
  const Costmap costmap = TwoRoomsWithADoor();
  const GeodesicPartition none = GeodesicVoronoi(costmap, {}, PlanOptions{});
  for (const int owner : none.owner) EXPECT_EQ(owner, -1);
  const std::vector<Point2> robots = {{0.0, 0.0}};
  const GeodesicPartition empty = GeodesicVoronoi(Costmap{}, robots, PlanOptions{});
  EXPECT_THAT(empty.owner, IsEmpty());
  EXPECT_EQ(empty.OwnerOf({0, 0}), -1);
}

TEST(GeodesicVoronoiTest, AnExpiredDeadlineStopsTheSearchIncomplete) {
  const Costmap costmap = TwoRoomsWithADoor();
  const std::vector<Point2> robots = {{0.35, 0.35}};
  PlanOptions options;
  options.deadline = Deadline::In(std::chrono::nanoseconds(0));
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, options);
  EXPECT_FALSE(partition.complete);
  for (const int owner : partition.owner) EXPECT_EQ(owner, -1);
}

}  // namespace
}  // namespace vorex
