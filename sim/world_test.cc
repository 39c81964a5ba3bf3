#include "sim/world.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/map_io.h"
#include "core/robot_spec.h"

namespace vorex {
namespace {

// The exact distance from "p" to the nearest obstacle square, by brute force.
double BruteClearance(const World& w, Point2 p) {
  const GridGeometry& g = w.geometry();
  const auto cell = g.CellOf(p);
  if (!cell || w.IsObstacle(*cell)) return 0.0;
  const double half = 0.5 * g.resolution();
  double best = std::numeric_limits<double>::infinity();
  for (int y = -1; y <= g.height(); ++y) {
    for (int x = -1; x <= g.width(); ++x) {
      if (!w.IsObstacle({x, y})) continue;
      const Point2 c = g.CenterOf({x, y});
      const double dx = std::max(std::abs(p.x - c.x) - half, 0.0);
      const double dy = std::max(std::abs(p.y - c.y) - half, 0.0);
      best = std::min(best, std::hypot(dx, dy));
    }
  }
  return best;
}

// Sizes of the 4-connected components of cells for which "in(index)" holds, largest first.
template <typename In>
std::vector<int64_t> ComponentSizes(const GridGeometry& g, In&& in) {
  std::vector<uint8_t> seen(static_cast<size_t>(g.cell_count()), 0);
  std::vector<int64_t> sizes;
  std::vector<int64_t> stack;
  for (int64_t s = 0; s < g.cell_count(); ++s) {
    if (seen[s] || !in(s)) continue;
    int64_t size = 0;
    seen[s] = 1;
    stack.assign(1, s);
    while (!stack.empty()) {
      const int64_t i = stack.back();
      stack.pop_back();
      ++size;
      const Cell c = g.CellAt(i);
      const Cell next[4] = {{c.x - 1, c.y}, {c.x + 1, c.y}, {c.x, c.y - 1}, {c.x, c.y + 1}};
      for (Cell n : next) {
        if (!g.Contains(n)) continue;
        const int64_t j = g.IndexOf(n);
        if (!seen[j] && in(j)) {
          seen[j] = 1;
          stack.push_back(j);
        }
      }
    }
    sizes.push_back(size);
  }
  std::sort(sizes.rbegin(), sizes.rend());
  return sizes;
}

// A mask of the largest 4-connected component of cells for which "in(index)" holds.
template <typename In>
std::vector<uint8_t> LargestComponent(const GridGeometry& g, In&& in) {
  std::vector<int32_t> label(static_cast<size_t>(g.cell_count()), -1);
  std::vector<int64_t> sizes;
  std::vector<int64_t> stack;
  for (int64_t s = 0; s < g.cell_count(); ++s) {
    if (label[s] >= 0 || !in(s)) continue;
    const int32_t id = static_cast<int32_t>(sizes.size());
    sizes.push_back(0);
    label[s] = id;
    stack.assign(1, s);
    while (!stack.empty()) {
      const int64_t i = stack.back();
      stack.pop_back();
      ++sizes[id];
      const Cell c = g.CellAt(i);
      const Cell next[4] = {{c.x - 1, c.y}, {c.x + 1, c.y}, {c.x, c.y - 1}, {c.x, c.y + 1}};
      for (Cell n : next) {
        if (!g.Contains(n)) continue;
        const int64_t j = g.IndexOf(n);
        if (label[j] < 0 && in(j)) {
          label[j] = id;
          stack.push_back(j);
        }
      }
    }
  }
  const int32_t best =
      static_cast<int32_t>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::vector<uint8_t> mask(label.size());
  for (size_t i = 0; i < label.size(); ++i) mask[i] = label[i] == best && !sizes.empty();
  return mask;
}

std::vector<std::string> SpecsUnderTest() {
  std::vector<std::string> specs = BuiltinWorldNames();
  for (int seed : {0, 1, 2, 3, 42, 1234}) specs.push_back("random:" + std::to_string(seed));
  return specs;
}

TEST(WorldTest, BuiltinWorldsHaveThePapersSizes) {
  struct Expected {
    const char* name;
    int width, height;
  };
  for (const Expected& e :
       {Expected{"corridor", 200, 200}, Expected{"hall", 400, 400}, Expected{"office", 120, 170}}) {
    const World w = MakeWorld(e.name);
    EXPECT_EQ(w.name(), e.name);
    EXPECT_EQ(w.geometry().resolution(), 0.1);
    EXPECT_EQ(w.geometry().origin(), (Point2{0.0, 0.0}));
    EXPECT_EQ(w.geometry().size(), (GridSize{e.width, e.height})) << e.name;
  }
}

TEST(WorldTest, BuiltinNamesAreTheThreePaperWorlds) {
  EXPECT_EQ(BuiltinWorldNames(), (std::vector<std::string>{"corridor", "hall", "office"}));
}

TEST(WorldTest, TruthIsBinaryAndFreeAreaIsPlausible) {
  for (const std::string& spec : SpecsUnderTest()) {
    const World w = MakeWorld(spec);
    int64_t free_cells = 0;
    for (int8_t v : w.truth().data()) {
      ASSERT_TRUE(v == kFree || v == kOccupied) << spec;
      free_cells += v == kFree;
    }
    EXPECT_EQ(w.FreeCellCount(), free_cells);
    const double share = static_cast<double>(free_cells) / w.geometry().cell_count();
    EXPECT_GT(share, 0.35) << spec;
    EXPECT_LT(share, 0.95) << spec;
  }
}

TEST(WorldTest, OuterBoundaryIsClosedAtLeastTwoCellsThick) {
  for (const std::string& spec : SpecsUnderTest()) {
    const World w = MakeWorld(spec);
    const GridGeometry& g = w.geometry();
    for (int y = 0; y < g.height(); ++y) {
      for (int x = 0; x < g.width(); ++x) {
        const bool border = x < 2 || y < 2 || x >= g.width() - 2 || y >= g.height() - 2;
        if (border) {
          ASSERT_TRUE(w.IsObstacle({x, y})) << spec << " " << x << "," << y;
        }
      }
    }
  }
}

TEST(WorldTest, FreeSpaceIsOneConnectedRegion) {
  for (const std::string& spec : SpecsUnderTest()) {
    const World w = MakeWorld(spec);
    const std::vector<int64_t> sizes =
        ComponentSizes(w.geometry(), [&](int64_t i) { return w.truth().data()[i] == kFree; });
    ASSERT_FALSE(sizes.empty()) << spec;
    EXPECT_EQ(sizes.size(), 1u) << spec;
    EXPECT_EQ(sizes[0], w.FreeCellCount()) << spec;
  }
}

TEST(WorldTest, AnInflatedRobotReachesNearlyAllOfTheSpaceItFits) {
  // A 0.105 m robot with 0.15 m of costmap inflation: the doors (>= 0.8 m) must let it through.
  constexpr double kInflated = 0.255;
  for (const std::string& spec : SpecsUnderTest()) {
    const World w = MakeWorld(spec);
    const GridGeometry& g = w.geometry();
    const std::vector<int64_t> sizes = ComponentSizes(
        g, [&](int64_t i) { return w.IsFreeDisc(g.CenterOf(g.CellAt(i)), kInflated); });
    int64_t total = 0;
    for (int64_t s : sizes) total += s;
    ASSERT_GT(total, 0);
    EXPECT_GE(static_cast<double>(sizes[0]) / total, 0.99) << spec << ": " << sizes.size();
  }
}

TEST(WorldTest, RandomWorldsAreDeterministicPerSeedAndDifferBetweenSeeds) {
  const World a = MakeWorld("random:7");
  const World b = MakeWorld("random:7");
  const World c = MakeWorld("random:8");
  EXPECT_EQ(a.geometry(), b.geometry());
  EXPECT_EQ(a.truth().data(), b.truth().data());
  EXPECT_TRUE(a.geometry() != c.geometry() || a.truth().data() != c.truth().data());
}

TEST(WorldTest, RandomWorldsSpanTwelveToFortyMetresAndStayConnected) {
  double min_side = 1e9, max_side = 0.0;
  for (int seed = 100; seed < 140; ++seed) {
    const World w = MakeWorld("random:" + std::to_string(seed));
    const double sx = w.geometry().width_m(), sy = w.geometry().height_m();
    EXPECT_GE(std::min(sx, sy), 12.0 - 1e-9);
    EXPECT_LE(std::max(sx, sy), 40.0 + 1e-9);
    min_side = std::min({min_side, sx, sy});
    max_side = std::max({max_side, sx, sy});
    const std::vector<int64_t> sizes =
        ComponentSizes(w.geometry(), [&](int64_t i) { return w.truth().data()[i] == kFree; });
    EXPECT_EQ(sizes.size(), 1u) << seed;
  }
  EXPECT_LT(min_side, 20.0);
  EXPECT_GT(max_side, 30.0);
}

TEST(WorldTest, UnknownSpecThrowsNamingItAndTheValidOnes) {
  for (const char* spec : {"moon", "random:", "random:abc", "random:-3", "Corridor"}) {
    try {
      MakeWorld(spec);
      ADD_FAILURE() << spec << " did not throw";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string("'") + spec + "'"), std::string::npos) << what;
      EXPECT_NE(what.find("corridor, hall, office, random:SEED"), std::string::npos) << what;
      EXPECT_NE(what.find(".yaml"), std::string::npos) << what;
    }
  }
}

TEST(WorldTest, UnknownCellsOfAMapAreWalls) {
  OccupancyGrid map(GridGeometry(0.1, {-1.0, 2.0}, {10, 10}), kFree);
  map.Set({5, 5}, kUnknown);
  map.Set({6, 5}, 40);  // below the obstacle threshold: free
  map.Set({7, 5}, 70);  // an obstacle
  const World w("test", map);
  EXPECT_TRUE(w.IsObstacle({5, 5}));
  EXPECT_FALSE(w.IsObstacle({6, 5}));
  EXPECT_TRUE(w.IsObstacle({7, 5}));
  EXPECT_TRUE(w.IsObstacle({-1, 0}));
  EXPECT_TRUE(w.IsObstacle({10, 3}));
  EXPECT_EQ(w.truth().At({5, 5}), kOccupied);
  EXPECT_EQ(w.truth().At({6, 5}), kFree);
  EXPECT_EQ(w.FreeCellCount(), 98);
  EXPECT_NEAR(w.FreeArea(), 0.98, 1e-12);
  EXPECT_EQ(w.geometry().origin(), (Point2{-1.0, 2.0}));
}

TEST(WorldTest, ClearanceIsTheDistanceToTheNearestObstacleSquare) {
  // A 4 m x 4 m free square; the outside of the grid is the only obstacle.
  const World open("open", OccupancyGrid(GridGeometry(0.1, {0.0, 0.0}, {40, 40}), kFree));
  EXPECT_NEAR(open.ClearanceAt({0.25, 2.0}), 0.25, 1e-12);
  EXPECT_NEAR(open.ClearanceAt({3.9, 1.0}), 0.1, 1e-12);
  EXPECT_GE(open.ClearanceAt({2.0, 2.0}), 2.0 - 0.2);
  EXPECT_LE(open.ClearanceAt({2.0, 2.0}), 2.0);
  EXPECT_EQ(open.ClearanceAt({-0.5, 1.0}), 0.0);
  // A single obstacle cell [1.0, 1.1] x [1.0, 1.1] in a larger room.
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {40, 40}), kFree);
  map.Set({10, 10}, kOccupied);
  const World pillar("pillar", map);
  EXPECT_NEAR(pillar.ClearanceAt({1.05, 1.3}), 0.2, 1e-12);
  EXPECT_NEAR(pillar.ClearanceAt({1.4, 1.5}), std::hypot(0.3, 0.4), 1e-12);
  EXPECT_EQ(pillar.ClearanceAt({1.05, 1.05}), 0.0);
}

TEST(WorldTest, ClearanceMatchesBruteForceInTheOffice) {
  const World w = MakeWorld("office");
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0.0, 12.0), uy(0.0, 17.0);
  int exact_checked = 0;
  for (int i = 0; i < 400; ++i) {
    const Point2 p{ux(rng), uy(rng)};
    const double brute = BruteClearance(w, p);
    const double fast = w.ClearanceAt(p);
    if (brute < World::kExactClearance) {
      EXPECT_NEAR(fast, brute, 1e-9) << p.x << "," << p.y;
      ++exact_checked;
    } else {
      EXPECT_LE(fast, brute + 1e-9);
      EXPECT_GE(fast, brute - 0.2);
    }
  }
  EXPECT_GT(exact_checked, 100);
}

TEST(WorldTest, IsFreeDiscAgreesWithBruteForce) {
  const World w = MakeWorld("corridor");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 20.0), ur(0.05, 1.0);
  for (int i = 0; i < 600; ++i) {
    const Point2 p{u(rng), u(rng)};
    const double r = ur(rng);
    const double brute = BruteClearance(w, p);
    if (std::abs(brute - r) < 1e-9) continue;
    EXPECT_EQ(w.IsFreeDisc(p, r), brute > 0.0 && brute >= r) << p.x << "," << p.y << " r " << r;
  }
}

TEST(WorldTest, SampleStartsIsDeterministicPerSeed) {
  const World w = MakeWorld("corridor");
  EXPECT_EQ(w.SampleStarts(3, 0.105, 11), w.SampleStarts(3, 0.105, 11));
  EXPECT_NE(w.SampleStarts(3, 0.105, 11), w.SampleStarts(3, 0.105, 12));
  EXPECT_TRUE(w.SampleStarts(0, 0.105, 11).empty());
  EXPECT_THROW(w.SampleStarts(-1, 0.105, 11), std::invalid_argument);
}

TEST(WorldTest, SampleStartsGivesAValidTeamDeployedTogether) {
  constexpr double kRadius = 0.105;
  for (const std::string& spec : SpecsUnderTest()) {
    const World w = MakeWorld(spec);
    const GridGeometry& g = w.geometry();
    // The largest 4-connected region of cells a robot's centre can occupy.
    const std::vector<uint8_t> region = LargestComponent(
        g, [&](int64_t i) { return w.IsFreeDisc(g.CenterOf(g.CellAt(i)), kRadius); });
    for (uint64_t seed = 0; seed < 5; ++seed) {
      for (int n : {1, 2, 3, 4}) {
        const std::vector<Pose2> starts = w.SampleStarts(n, kRadius, seed);
        ASSERT_EQ(starts.size(), static_cast<size_t>(n)) << spec;
        for (size_t i = 0; i < starts.size(); ++i) {
          const Point2 p = starts[i].position();
          EXPECT_GE(w.ClearanceAt(p), kRadius + World::kStartMargin) << spec;
          EXPECT_TRUE(region[g.IndexOf(*g.CellOf(p))]) << spec;
          EXPECT_GE(starts[i].yaw, -std::numbers::pi);
          EXPECT_LT(starts[i].yaw, std::numbers::pi);
          EXPECT_LE(Distance(p, starts[0].position()), World::kTeamSpread + 1e-9) << spec;
          for (size_t j = 0; j < i; ++j) {
            EXPECT_GE(Distance(p, starts[j].position()), World::kStartSpacing) << spec;
          }
        }
      }
    }
  }
}

TEST(WorldTest, SampleStartsSpreadsOverTheWorldAcrossSeeds) {
  const World w = MakeWorld("hall");
  double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    const Pose2 p = w.SampleStarts(1, 0.105, seed)[0];
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  EXPECT_GT(max_x - min_x, 15.0);
  EXPECT_GT(max_y - min_y, 15.0);
}

TEST(WorldTest, SampleStartsThrowsWhenTheTeamDoesNotFit) {
  // A 1.6 m x 1.6 m room: one robot fits, three cannot be 1 m apart.
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {16, 16}), kFree);
  const World w("cell", map);
  EXPECT_EQ(w.SampleStarts(1, 0.105, 1).size(), 1u);
  EXPECT_THROW(w.SampleStarts(3, 0.105, 1), std::runtime_error);
  const World solid("solid", OccupancyGrid(GridGeometry(0.1, {0.0, 0.0}, {16, 16}), kOccupied));
  EXPECT_THROW(solid.SampleStarts(1, 0.105, 1), std::runtime_error);
}

TEST(WorldTest, LoadsAMapFileAndTreatsUnknownAsWall) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vorex_world_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  OccupancyGrid map(GridGeometry(0.05, {-2.0, -1.0}, {60, 40}), kFree);
  for (int x = 0; x < 60; ++x) map.Set({x, 0}, kOccupied);
  for (int y = 0; y < 40; ++y) map.Set({59, y}, kUnknown);
  SaveMap(map, dir / "room.yaml");
  const World w = MakeWorld((dir / "room.yaml").string());
  std::filesystem::remove_all(dir);
  EXPECT_EQ(w.geometry().size(), (GridSize{60, 40}));
  EXPECT_NEAR(w.geometry().resolution(), 0.05, 1e-9);
  EXPECT_NEAR(w.geometry().origin().x, -2.0, 1e-9);
  EXPECT_TRUE(w.IsObstacle({10, 0}));
  EXPECT_TRUE(w.IsObstacle({59, 20}));
  EXPECT_FALSE(w.IsObstacle({10, 20}));
  EXPECT_EQ(w.FreeCellCount(), 59 * 39);
}

TEST(WorldTest, MissingMapFileThrowsMapFileError) {
  EXPECT_THROW(MakeWorld("/nonexistent/vorex/map.yaml"), MapFileError);
}

}  // namespace
TEST(WorldTest, ALargeTeamThatDoesNotFitWithinTheSpreadIsSpreadFurther) {
  // The warehouse's aisles have no room for 32 robots 1 m apart within 3 m of the first.
  const char* source = std::getenv("VOREX_SOURCE_DIR");
  const World warehouse = MakeWorld(std::string(source != nullptr ? source : ".") +
                                    "/../shared/maps/nav2/warehouse.yaml");
  const RobotSpec spec;
  const std::vector<Pose2> starts = warehouse.SampleStarts(32, spec.radius, 11);
  ASSERT_EQ(starts.size(), 32u);
  double widest = 0.0;
  for (size_t i = 0; i < starts.size(); ++i) {
    EXPECT_TRUE(warehouse.IsFreeDisc(starts[i].position(), spec.radius + World::kStartMargin));
    for (size_t j = i + 1; j < starts.size(); ++j) {
      const double d = Distance(starts[i].position(), starts[j].position());
      EXPECT_GE(d, World::kStartSpacing);
      widest = std::max(widest, d);
    }
  }
  EXPECT_GT(widest, World::kTeamSpread);
  EXPECT_EQ(warehouse.SampleStarts(32, spec.radius, 11), starts) << "deterministic in the seed";
}

}  // namespace vorex
