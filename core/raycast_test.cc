#include "core/raycast.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <ostream>
#include <random>
#include <set>
#include <utility>
#include <vector>

namespace vorex {

// Readable cells in test failures.
void PrintTo(const Cell& c, std::ostream* os) { *os << "(" << c.x << ", " << c.y << ")"; }

namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

// A 10 x 8 grid of 1 m cells with its origin at (0, 0), so world and cell units agree.
GridGeometry UnitGrid() { return GridGeometry(1.0, {0.0, 0.0}, {10, 8}); }

std::vector<Cell> Traverse(const GridGeometry& g, Point2 from, Point2 to) {
  std::vector<Cell> cells;
  TraverseSegment(g, from, to, [&](Cell c) {
    cells.push_back(c);
    return true;
  });
  return cells;
}

TEST(TraverseSegmentTest, AxisAlignedSegmentVisitsEveryCellInOrder) {
  EXPECT_THAT(Traverse(UnitGrid(), {0.5, 2.5}, {4.2, 2.5}),
              ElementsAre(Cell{0, 2}, Cell{1, 2}, Cell{2, 2}, Cell{3, 2}, Cell{4, 2}));
  EXPECT_THAT(Traverse(UnitGrid(), {3.5, 0.5}, {3.5, 2.9}),
              ElementsAre(Cell{3, 0}, Cell{3, 1}, Cell{3, 2}));
}

TEST(TraverseSegmentTest, NegativeDirectionsVisitCellsBackwards) {
  EXPECT_THAT(Traverse(UnitGrid(), {4.5, 1.5}, {1.5, 1.5}),
              ElementsAre(Cell{4, 1}, Cell{3, 1}, Cell{2, 1}, Cell{1, 1}));
  EXPECT_THAT(Traverse(UnitGrid(), {2.5, 3.5}, {2.5, 0.1}),
              ElementsAre(Cell{2, 3}, Cell{2, 2}, Cell{2, 1}, Cell{2, 0}));
}

TEST(TraverseSegmentTest, DiagonalSegmentVisitsEdgeConnectedCells) {
  // Slope 0.5 from (0.2, 0.3): crosses x = 1 at y = 0.7, y = 1 at x = 1.6, x = 2 at y = 1.2.
  EXPECT_THAT(Traverse(UnitGrid(), {0.2, 0.3}, {2.2, 1.3}),
              ElementsAre(Cell{0, 0}, Cell{1, 0}, Cell{1, 1}, Cell{2, 1}));
  // The mirror image, going down and left.
  EXPECT_THAT(Traverse(UnitGrid(), {2.2, 1.3}, {0.2, 0.3}),
              ElementsAre(Cell{2, 1}, Cell{1, 1}, Cell{1, 0}, Cell{0, 0}));
}

TEST(TraverseSegmentTest, ExactCornerPassVisitsTheCellAboveOrBelowTheCorner) {
  EXPECT_THAT(Traverse(UnitGrid(), {0.5, 0.5}, {2.5, 2.5}),
              ElementsAre(Cell{0, 0}, Cell{0, 1}, Cell{1, 1}, Cell{1, 2}, Cell{2, 2}));
  EXPECT_THAT(Traverse(UnitGrid(), {2.5, 2.5}, {0.5, 0.5}),
              ElementsAre(Cell{2, 2}, Cell{2, 1}, Cell{1, 1}, Cell{1, 0}, Cell{0, 0}));
  EXPECT_THAT(Traverse(UnitGrid(), {2.5, 0.5}, {0.5, 2.5}),
              ElementsAre(Cell{2, 0}, Cell{2, 1}, Cell{1, 1}, Cell{1, 2}, Cell{0, 2}));
}

TEST(TraverseSegmentTest, SegmentFromOutsideStartsWhereItEnters) {
  EXPECT_THAT(Traverse(UnitGrid(), {-2.0, 1.5}, {2.5, 1.5}),
              ElementsAre(Cell{0, 1}, Cell{1, 1}, Cell{2, 1}));
  EXPECT_THAT(Traverse(UnitGrid(), {12.0, 7.5}, {8.5, 7.5}), ElementsAre(Cell{9, 7}, Cell{8, 7}));
  EXPECT_THAT(Traverse(UnitGrid(), {1.5, 20.0}, {1.5, 6.5}), ElementsAre(Cell{1, 7}, Cell{1, 6}));
}

TEST(TraverseSegmentTest, SegmentLeavingTheGridStopsAtItsBorder) {
  EXPECT_THAT(Traverse(UnitGrid(), {7.5, 1.5}, {30.0, 1.5}),
              ElementsAre(Cell{7, 1}, Cell{8, 1}, Cell{9, 1}));
  EXPECT_THAT(Traverse(UnitGrid(), {0.5, 1.5}, {0.5, -5.0}), ElementsAre(Cell{0, 1}, Cell{0, 0}));
}

TEST(TraverseSegmentTest, SegmentCrossingTheWholeGridVisitsOnlyInsideCells) {
  const auto cells = Traverse(UnitGrid(), {-5.0, 3.5}, {15.0, 3.5});
  ASSERT_EQ(cells.size(), 10u);
  EXPECT_EQ(cells.front(), (Cell{0, 3}));
  EXPECT_EQ(cells.back(), (Cell{9, 3}));
}

TEST(TraverseSegmentTest, SegmentMissingTheGridVisitsNothing) {
  EXPECT_THAT(Traverse(UnitGrid(), {-3.0, -1.0}, {-1.0, 5.0}), IsEmpty());
  EXPECT_THAT(Traverse(UnitGrid(), {-1.0, 9.0}, {12.0, 8.5}), IsEmpty());
}

TEST(TraverseSegmentTest, PointsOnTheFarEdgesAreOutsideTheGrid) {
  // x = 10 and y = 8 belong to the cells beyond the grid, as in GridGeometry::CellOf.
  EXPECT_THAT(Traverse(UnitGrid(), {10.0, 2.5}, {12.0, 2.5}), IsEmpty());
  EXPECT_THAT(Traverse(UnitGrid(), {10.0, 1.0}, {10.0, 5.0}), IsEmpty());
  EXPECT_THAT(Traverse(UnitGrid(), {4.5, 8.0}, {4.5, 8.0}), IsEmpty());
  // Moving back in from the far edge enters the last column.
  EXPECT_THAT(Traverse(UnitGrid(), {10.0, 2.5}, {8.5, 2.5}), ElementsAre(Cell{9, 2}, Cell{8, 2}));
}

TEST(TraverseSegmentTest, ZeroLengthSegmentVisitsTheCellContainingIt) {
  EXPECT_THAT(Traverse(UnitGrid(), {3.3, 4.7}, {3.3, 4.7}), ElementsAre(Cell{3, 4}));
  EXPECT_THAT(Traverse(UnitGrid(), {3.0, 4.0}, {3.0, 4.0}), ElementsAre(Cell{3, 4}));
  EXPECT_THAT(Traverse(UnitGrid(), {-0.5, 4.0}, {-0.5, 4.0}), IsEmpty());
}

TEST(TraverseSegmentTest, StopsWhenVisitReturnsFalse) {
  std::vector<Cell> cells;
  const bool finished = TraverseSegment(UnitGrid(), {0.5, 0.5}, {9.5, 0.5}, [&](Cell c) {
    cells.push_back(c);
    return c.x < 3;
  });
  EXPECT_FALSE(finished);
  EXPECT_THAT(cells, ElementsAre(Cell{0, 0}, Cell{1, 0}, Cell{2, 0}, Cell{3, 0}));
  EXPECT_TRUE(TraverseSegment(UnitGrid(), {0.5, 0.5}, {2.5, 0.5}, [](Cell) { return true; }));
}

TEST(TraverseSegmentTest, NonFiniteInputOrEmptyGridVisitsNothing) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_THAT(Traverse(UnitGrid(), {kNan, 1.0}, {2.0, 2.0}), IsEmpty());
  EXPECT_THAT(Traverse(UnitGrid(), {1.0, 1.0}, {kInf, 2.0}), IsEmpty());
  EXPECT_EQ(Traverse(UnitGrid(), {1.5, 1.5}, {1e300, 1.5}).size(), 9u)
      << "a huge but finite segment is clipped like any other";
  EXPECT_THAT(Traverse(GridGeometry(1.0, {0, 0}, {0, 0}), {0.0, 0.0}, {0.0, 0.0}), IsEmpty());
  EXPECT_THAT(Traverse(GridGeometry(1.0, {0, 0}, {5, 0}), {0.5, 0.0}, {3.0, 0.0}), IsEmpty());
}

TEST(TraverseSegmentTest, HonoursResolutionAndOrigin) {
  const GridGeometry g(0.05, {-1.0, -2.0}, {40, 40});
  // Cell (2, 3) spans x in [-0.9, -0.85), y in [-1.85, -1.8).
  EXPECT_THAT(Traverse(g, {-0.875, -1.825}, {-0.775, -1.825}),
              ElementsAre(Cell{2, 3}, Cell{3, 3}, Cell{4, 3}));
}

// The squared distance from "p" to the segment "a" -> "b".
double SquaredDistanceToSegment(Point2 p, Point2 a, Point2 b) {
  const Point2 ab = b - a;
  const double len2 = Dot(ab, ab);
  const double t = len2 == 0.0 ? 0.0 : std::clamp(Dot(p - a, ab) / len2, 0.0, 1.0);
  const Point2 d = p - (a + t * ab);
  return Dot(d, d);
}

// True when the segment passes within "eps" [cells] of a corner of "c" (unit grid).
bool PassesNearACorner(Cell c, Point2 a, Point2 b, double eps) {
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      const Point2 corner{static_cast<double>(c.x + i), static_cast<double>(c.y + j)};
      if (SquaredDistanceToSegment(corner, a, b) <= eps * eps) return true;
    }
  }
  return false;
}

TEST(TraverseSegmentTest, MatchesBruteForceSamplingOnRandomSegments) {
  const GridGeometry g = UnitGrid();
  std::mt19937 rng(20240601);
  std::uniform_real_distribution<double> coord_x(-3.0, 13.0), coord_y(-3.0, 11.0);
  int compared = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    Point2 a{coord_x(rng), coord_y(rng)}, b{coord_x(rng), coord_y(rng)};
    if (trial % 10 == 0) b = {std::round(b.x), std::round(b.y)};  // ends on cell corners
    if (trial % 10 == 1) a = {std::round(a.x), a.y};              // starts on a cell border
    if (trial % 10 == 2) b.y = a.y;                               // horizontal
    const std::vector<Cell> cells = Traverse(g, a, b);

    // Reference: every cell that a dense sampling of the segment lands in.
    const int samples = static_cast<int>(Distance(a, b) * 2000.0) + 2;
    std::set<std::pair<int, int>> sampled;
    for (int i = 0; i <= samples; ++i) {
      const double t = static_cast<double>(i) / samples;
      const Point2 p = i == samples ? b : a + t * (b - a);
      if (const auto c = g.CellOf(p)) sampled.insert({c->x, c->y});
    }
    std::set<std::pair<int, int>> visited;
    for (size_t i = 0; i < cells.size(); ++i) {
      ASSERT_TRUE(g.Contains(cells[i])) << "trial " << trial;
      ASSERT_TRUE(visited.insert({cells[i].x, cells[i].y}).second)
          << "trial " << trial << " visits a cell twice";
      if (i > 0) {
        const int step =
            std::abs(cells[i].x - cells[i - 1].x) + std::abs(cells[i].y - cells[i - 1].y);
        ASSERT_EQ(step, 1) << "trial " << trial << " is not edge-connected";
      }
    }
    if (const auto first = g.CellOf(a)) {
      ASSERT_FALSE(cells.empty());
      EXPECT_EQ(cells.front(), *first) << "trial " << trial;
    }
    if (const auto last = g.CellOf(b)) {
      ASSERT_FALSE(cells.empty());
      EXPECT_EQ(cells.back(), *last) << "trial " << trial;
    }
    // Only cells the segment touches at (or within sampling distance of) a corner may differ.
    constexpr double kCornerEps = 1e-3;
    for (const auto& [x, y] : visited) {
      if (!sampled.contains({x, y})) {
        EXPECT_TRUE(PassesNearACorner({x, y}, a, b, kCornerEps))
            << "trial " << trial << ": extra cell (" << x << ", " << y << ")";
      }
    }
    for (const auto& [x, y] : sampled) {
      if (!visited.contains({x, y})) {
        EXPECT_TRUE(PassesNearACorner({x, y}, a, b, kCornerEps))
            << "trial " << trial << ": missed cell (" << x << ", " << y << ")";
      }
    }
    if (!sampled.empty()) ++compared;
  }
  EXPECT_GT(compared, 1000) << "too few random segments hit the grid to mean anything";
}

// A 20 x 20 grid of 0.1 m cells at origin (-1, -1) with a wall in column 15 (x in [0.5, 0.6)).
class CastRayTest : public ::testing::Test {
 protected:
  GridGeometry geometry_{0.1, {-1.0, -1.0}, {20, 20}};
  std::function<bool(Cell)> wall_ = [](Cell c) { return c.x == 15; };
};

TEST_F(CastRayTest, DistanceToAWallAheadIsExact) {
  EXPECT_NEAR(CastRay(geometry_, {0.0, 0.0}, 0.0, 5.0, wall_), 0.5, 1e-9);
  EXPECT_NEAR(CastRay(geometry_, {-0.73, 0.21}, 0.0, 5.0, wall_), 1.23, 1e-9);
}

TEST_F(CastRayTest, DistanceToAWallAtAnAngleIsExact) {
  const double angle = 0.4;
  const double expected = 0.5 / std::cos(angle);
  EXPECT_NEAR(CastRay(geometry_, {0.0, -0.5}, angle, 5.0, wall_), expected, 1e-9);
  EXPECT_NEAR(CastRay(geometry_, {0.0, 0.5}, -angle, 5.0, wall_), expected, 1e-9);
}

TEST_F(CastRayTest, NegativeDirectionHitsTheFarSideOfACell) {
  // From x = 0.9 looking back (-x): the wall's right face is at x = 0.6.
  EXPECT_NEAR(CastRay(geometry_, {0.9, 0.05}, std::numbers::pi, 5.0, wall_), 0.3, 1e-9);
  const auto floor_row = [](Cell c) { return c.y == 2; };  // y in [-0.8, -0.7)
  EXPECT_NEAR(CastRay(geometry_, {0.0, 0.0}, -std::numbers::pi / 2, 5.0, floor_row), 0.7, 1e-9);
}

TEST_F(CastRayTest, ReturnsMaxRangeWhenNothingIsBlockedWithinIt) {
  EXPECT_EQ(CastRay(geometry_, {0.0, 0.0}, 0.0, 0.3, wall_), 0.3);
  EXPECT_EQ(CastRay(geometry_, {0.0, 0.0}, std::numbers::pi / 2, 5.0, wall_), 5.0);
}

TEST_F(CastRayTest, ReturnsZeroWhenTheOriginCellIsBlocked) {
  EXPECT_EQ(CastRay(geometry_, {0.55, 0.0}, 0.0, 5.0, wall_), 0.0);
  EXPECT_EQ(CastRay(geometry_, {0.55, 0.0}, std::numbers::pi, 5.0, wall_), 0.0);
}

TEST_F(CastRayTest, OriginOutsideTheGridMeasuresFromTheOrigin) {
  // From x = -2 (1 m left of the grid) to the wall at x = 0.5.
  EXPECT_NEAR(CastRay(geometry_, {-2.0, 0.05}, 0.0, 5.0, wall_), 2.5, 1e-9);
  EXPECT_NEAR(CastRay(geometry_, {-2.0, 0.05}, 0.0, 2.0, wall_), 2.0, 1e-12);
}

TEST_F(CastRayTest, RayThroughACornerCannotSlipBetweenDiagonalObstacles) {
  // Blocked cells (1, 0) and (0, 1) on a unit grid: a 45 degree ray from the centre of (0, 0)
  // passes exactly through their shared corner and must stop there.
  const GridGeometry g(1.0, {0.0, 0.0}, {4, 4});
  const auto diagonal_wall = [](Cell c) {
    return (c.x == 1 && c.y == 0) || (c.x == 0 && c.y == 1);
  };
  EXPECT_NEAR(CastRay(g, {0.5, 0.5}, std::numbers::pi / 4, 10.0, diagonal_wall), std::sqrt(0.5),
              1e-9);
}

}  // namespace
}  // namespace vorex
