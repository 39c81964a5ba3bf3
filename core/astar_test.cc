#include "core/astar.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace vorex {
namespace {

using std::chrono_literals::operator""ns;

constexpr double kResolution = 0.05;  // [m/cell]

// A costmap drawn as text, row 0 first: '.' free, '#' lethal, 'i' inscribed, '?' unknown,
// '1'..'9' cost 25 * digit.
Costmap Draw(const std::vector<std::string>& rows) {
  const int height = static_cast<int>(rows.size());
  const int width = static_cast<int>(rows.front().size());
  const GridGeometry geometry(kResolution, {0.0, 0.0}, {width, height});
  std::vector<uint8_t> cost(static_cast<size_t>(geometry.cell_count()));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const char ch = rows[y][x];
      uint8_t v = Costmap::kFree;
      if (ch == '#') v = Costmap::kLethal;
      if (ch == 'i') v = Costmap::kInscribed;
      if (ch == '?') v = Costmap::kNoInformation;
      if (ch >= '1' && ch <= '9') v = static_cast<uint8_t>(25 * (ch - '0'));
      cost[geometry.IndexOf({x, y})] = v;
    }
  }
  return Costmap(geometry, std::move(cost));
}

Costmap Open(int width, int height) {
  const GridGeometry geometry(kResolution, {0.0, 0.0}, {width, height});
  return Costmap(geometry, std::vector<uint8_t>(geometry.cell_count(), Costmap::kFree));
}

double OctileMetres(Cell a, Cell b) {
  const int dx = std::abs(a.x - b.x);
  const int dy = std::abs(a.y - b.y);
  return kResolution * (std::max(dx, dy) + (std::numbers::sqrt2 - 1.0) * std::min(dx, dy));
}

// Checks that "path" is a chain of 8-neighbour moves over traversable cells.
void ExpectValidPath(const Costmap& costmap, const PlanResult& r, Cell start, Cell goal,
                     bool allow_unknown) {
  ASSERT_EQ(r.status, PlanStatus::kFound);
  ASSERT_FALSE(r.cells.empty());
  EXPECT_EQ(r.cells.front(), start);
  EXPECT_EQ(r.cells.back(), goal);
  for (size_t i = 0; i < r.cells.size(); ++i) {
    EXPECT_TRUE(costmap.IsTraversable(r.cells[i], allow_unknown));
    if (i == 0) continue;
    const int dx = r.cells[i].x - r.cells[i - 1].x;
    const int dy = r.cells[i].y - r.cells[i - 1].y;
    EXPECT_LE(std::abs(dx), 1);
    EXPECT_LE(std::abs(dy), 1);
    EXPECT_FALSE(dx == 0 && dy == 0);
  }
}

TEST(AStarTest, FindsOctileShortestPathOnAnOpenGrid) {
  const Costmap costmap = Open(40, 30);
  for (const auto& [start, goal] : std::vector<std::pair<Cell, Cell>>{
           {{0, 0}, {39, 29}}, {{5, 3}, {30, 7}}, {{20, 29}, {20, 0}}, {{39, 0}, {0, 12}}}) {
    const PlanResult r = PlanPath(costmap, start, goal, {});
    ExpectValidPath(costmap, r, start, goal, true);
    EXPECT_NEAR(r.length_m, OctileMetres(start, goal), 1e-9);
    EXPECT_NEAR(r.cost_m, OctileMetres(start, goal), 1e-9);  // all cells cost 0
  }
}

TEST(AStarTest, ReturnsTheSingleCellWhenStartIsGoal) {
  const PlanResult r = PlanPath(Open(5, 5), {2, 2}, {2, 2}, {});
  EXPECT_EQ(r.status, PlanStatus::kFound);
  EXPECT_EQ(r.cells, (std::vector<Cell>{Cell{2, 2}}));
  EXPECT_EQ(r.length_m, 0.0);
}

TEST(AStarTest, ReturnsStartBlockedForALethalOrOutsideStart) {
  const Costmap costmap = Draw({"#....", ".....", "....."});
  EXPECT_EQ(PlanPath(costmap, {0, 0}, {4, 2}, {}).status, PlanStatus::kStartBlocked);
  EXPECT_EQ(PlanPath(costmap, {-1, 0}, {4, 2}, {}).status, PlanStatus::kStartBlocked);
  EXPECT_EQ(PlanPath(costmap, {5, 0}, {4, 2}, {}).status, PlanStatus::kStartBlocked);
  EXPECT_TRUE(PlanPath(costmap, {0, 0}, {4, 2}, {}).cells.empty());
}

TEST(AStarTest, ReturnsGoalBlockedForAnInscribedOrOutsideGoal) {
  const Costmap costmap = Draw({".....", "..i..", "....."});
  EXPECT_EQ(PlanPath(costmap, {0, 0}, {2, 1}, {}).status, PlanStatus::kGoalBlocked);
  EXPECT_EQ(PlanPath(costmap, {0, 0}, {2, 3}, {}).status, PlanStatus::kGoalBlocked);
}

TEST(AStarTest, ReturnsNoPathWhenGoalIsWalledOff) {
  const Costmap costmap = Draw({
      ".....#...",
      ".....#...",
      ".....#...",
      ".....#...",
  });
  const PlanResult r = PlanPath(costmap, {0, 0}, {8, 3}, {});
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  EXPECT_TRUE(r.cells.empty());
}

TEST(AStarTest, ReturnsDeadlineWhenTheDeadlineHasPassed) {
  PlanOptions options;
  options.deadline = Deadline::In(0ns);
  const PlanResult r = PlanPath(Open(50, 50), {0, 0}, {49, 49}, options);
  EXPECT_EQ(r.status, PlanStatus::kDeadline);
  EXPECT_TRUE(r.cells.empty());
}

TEST(AStarTest, DoesNotCutCornersBetweenDiagonalObstacles) {
  // The only diagonal gap between (1,0)-(0,1) blockers must not be squeezed through.
  const Costmap costmap = Draw({
      ".#...",
      "#....",
      ".....",
  });
  EXPECT_EQ(PlanPath(costmap, {0, 0}, {2, 2}, {}).status, PlanStatus::kNoPath);

  // Around a single obstacle corner the path takes two orthogonal steps instead of a diagonal.
  const Costmap corner = Draw({
      "...",
      ".#.",
      "...",
  });
  const PlanResult r = PlanPath(corner, {0, 1}, {1, 2}, {});
  ExpectValidPath(corner, r, {0, 1}, {1, 2}, true);
  EXPECT_EQ(r.cells.size(), 3u);
  EXPECT_NEAR(r.length_m, 2 * kResolution, 1e-12);
}

TEST(AStarTest, PathAvoidsInscribedCellsOfAnInflatedMap) {
  OccupancyGrid map(GridGeometry(kResolution, {0.0, 0.0}, {60, 40}), kFree);
  for (int y = 0; y < 30; ++y) map.Set({30, y}, kOccupied);  // a wall with a gap at the top
  InflationParams params;
  params.robot_radius = 0.15;
  const Costmap costmap = InflateObstacles(map, params);
  const PlanResult r = PlanPath(costmap, {10, 5}, {50, 5}, {});
  ExpectValidPath(costmap, r, {10, 5}, {50, 5}, true);
  for (Cell c : r.cells) {
    EXPECT_LT(costmap.At(c), Costmap::kInscribed);
    EXPECT_GE(c.x == 30 ? c.y : 40, 33);  // crosses the wall's column clear of its end
  }
}

TEST(AStarTest, PrefersCheaperDetourWhenCostIsWeighted) {
  // A band of cost 225 in the middle row: with weight the path goes around it.
  const Costmap costmap = Draw({
      ".........",
      ".........",
      "..99999..",
      ".........",
      ".........",
  });
  PlanOptions shortest;
  shortest.cost_weight = 0.0;
  const PlanResult straight = PlanPath(costmap, {4, 0}, {4, 4}, shortest);
  ASSERT_EQ(straight.status, PlanStatus::kFound);
  EXPECT_NEAR(straight.length_m, 4 * kResolution, 1e-12);

  PlanOptions weighted;
  weighted.cost_weight = 0.1;
  const PlanResult around = PlanPath(costmap, {4, 0}, {4, 4}, weighted);
  ASSERT_EQ(around.status, PlanStatus::kFound);
  for (Cell c : around.cells) EXPECT_EQ(costmap.At(c), Costmap::kFree);
  EXPECT_GT(around.length_m, straight.length_m);
  EXPECT_LT(around.cost_m, 3 * kResolution + kResolution * (1.0 + 0.1 * 225));
}

TEST(AStarTest, CrossesUnknownOnlyWhenAllowed) {
  const Costmap costmap = Draw({
      "....#....",
      "....?....",
      "....#....",
  });
  PlanOptions allow;
  allow.allow_unknown = true;
  const PlanResult through = PlanPath(costmap, {0, 1}, {8, 1}, allow);
  ExpectValidPath(costmap, through, {0, 1}, {8, 1}, true);

  PlanOptions forbid;
  forbid.allow_unknown = false;
  EXPECT_EQ(PlanPath(costmap, {0, 1}, {8, 1}, forbid).status, PlanStatus::kNoPath);
  EXPECT_EQ(PlanPath(costmap, {0, 1}, {4, 1}, forbid).status, PlanStatus::kGoalBlocked);
  EXPECT_EQ(PlanPath(costmap, {4, 1}, {0, 1}, forbid).status, PlanStatus::kStartBlocked);
}

TEST(AStarTest, ChargesUnknownCellsTheUnknownCost) {
  const Costmap costmap = Draw({"..?.."});
  PlanOptions options;
  options.cost_weight = 0.01;
  options.unknown_cost = 100;
  const PlanResult r = PlanPath(costmap, {0, 0}, {4, 0}, options);
  ASSERT_EQ(r.status, PlanStatus::kFound);
  EXPECT_NEAR(r.cost_m, 3 * kResolution + kResolution * (1.0 + 0.01 * 100), 1e-9);
}

TEST(AStarTest, IsDeterministic) {
  const Costmap costmap = Open(30, 30);
  const PlanResult a = PlanPath(costmap, {0, 0}, {29, 17}, {});
  const PlanResult b = PlanPath(costmap, {0, 0}, {29, 17}, {});
  EXPECT_EQ(a.cells, b.cells);
}

// A 400 x 400 maze-like map (walls with offset gaps) as a timing smoke test.
Costmap BigMaze() {
  OccupancyGrid map(GridGeometry(kResolution, {0.0, 0.0}, {400, 400}), kFree);
  for (int x = 40; x < 400; x += 40) {
    const int gap = (x / 40) % 2 == 0 ? 20 : 380;
    for (int y = 0; y < 400; ++y) {
      if (std::abs(y - gap) > 6) map.Set({x, y}, kOccupied);
    }
  }
  return InflateObstacles(map, {});
}

TEST(AStarTest, PlansAcrossAnOpen400By400Grid) {
  const Costmap costmap = Open(400, 400);
  PlanResult r;
  r = PlanPath(costmap, {0, 0}, {399, 150}, {});
  ASSERT_EQ(r.status, PlanStatus::kFound);
}

// The worst case: walls with alternating gaps make A* expand nearly every cell.
TEST(AStarTest, PlansThroughA400By400Maze) {
  const Costmap costmap = BigMaze();
  PlanResult r;
  r = PlanPath(costmap, {5, 5}, {395, 395}, {});
  ASSERT_EQ(r.status, PlanStatus::kFound);
}

TEST(DistanceFieldTest, AgreesWithAStarPathCosts) {
  const Costmap costmap = Draw({
      "..........",
      "..####....",
      "..#..3#...",
      "..#.?.#...",
      "......##..",
      "...1......",
  });
  for (bool allow_unknown : {true, false}) {
    PlanOptions options;
    options.allow_unknown = allow_unknown;
    const DistanceField field = ComputeDistanceField(costmap, {0, 0}, options);
    EXPECT_TRUE(field.complete);
    for (int y = 0; y < costmap.geometry().height(); ++y) {
      for (int x = 0; x < costmap.geometry().width(); ++x) {
        const PlanResult r = PlanPath(costmap, {0, 0}, {x, y}, options);
        SCOPED_TRACE(::testing::Message() << "x=" << x << " y=" << y);
        if (r.status == PlanStatus::kFound) {
          ASSERT_TRUE(field.Reachable({x, y}));
          EXPECT_NEAR(field.At({x, y}), r.cost_m, 1e-5);
        } else {
          EXPECT_FALSE(field.Reachable({x, y}));
        }
      }
    }
  }
}

TEST(DistanceFieldTest, IsInfiniteEverywhereFromABlockedSource) {
  const Costmap costmap = Draw({"#...", "...."});
  const DistanceField field = ComputeDistanceField(costmap, {0, 0}, {});
  for (float v : field.cost) EXPECT_TRUE(std::isinf(v));
  EXPECT_FALSE(field.Reachable({1, 1}));
}

TEST(DistanceFieldTest, ReportsCellsOutsideTheGridUnreachable) {
  const DistanceField field = ComputeDistanceField(Open(4, 4), {0, 0}, {});
  EXPECT_TRUE(field.Reachable({3, 3}));
  EXPECT_FALSE(field.Reachable({4, 0}));
  EXPECT_FALSE(field.Reachable({0, -1}));
  EXPECT_EQ(field.At({0, 0}), 0.0f);
}

TEST(DistanceFieldTest, StopsIncompleteWhenTheDeadlineHasPassed) {
  PlanOptions options;
  options.deadline = Deadline::In(0ns);
  const DistanceField field = ComputeDistanceField(Open(20, 20), {0, 0}, options);
  EXPECT_FALSE(field.complete);
  EXPECT_FALSE(field.Reachable({19, 19}));
}

// A costmap of random obstacles, inflated costs and unknown cells (seeded).
Costmap RandomCostmap(int width, int height, uint32_t seed) {
  std::vector<uint8_t> cost(static_cast<size_t>(width) * height);
  uint32_t state = seed;
  for (uint8_t& c : cost) {
    state = state * 1664525u + 1013904223u;
    const uint32_t r = (state >> 8) % 100;
    c = r < 15 ? Costmap::kLethal : r < 20 ? Costmap::kNoInformation : r < 40 ? r * 6 : 0;
  }
  return Costmap(GridGeometry(kResolution, {0.0, 0.0}, {width, height}), std::move(cost));
}

TEST(LazyDistanceFieldTest, EqualsTheFullFieldBitForBitInAnyReadOrder) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const Costmap costmap = RandomCostmap(37, 29, seed);
    for (bool allow_unknown : {true, false}) {
      PlanOptions options;
      options.allow_unknown = allow_unknown;
      const Cell source{18, 14};
      const DistanceField full = ComputeDistanceField(costmap, source, options);
      // Read far cells first, then everything backwards, so that reads land both inside and
      // beyond what the search has settled.
      const LazyDistanceField lazy(costmap, source, options);
      std::vector<Cell> order{{36, 28}, {0, 0}, {18, 14}};
      for (int64_t i = costmap.geometry().cell_count() - 1; i >= 0; --i) {
        order.push_back(costmap.geometry().CellAt(i));
      }
      for (const Cell c : order) {
        SCOPED_TRACE(::testing::Message() << "seed=" << seed << " x=" << c.x << " y=" << c.y);
        EXPECT_EQ(lazy.Reachable(c), full.Reachable(c));
        const float a = full.At(c), b = lazy.Cost(c);
        EXPECT_TRUE(a == b || (std::isinf(a) && std::isinf(b)));
      }
      EXPECT_TRUE(lazy.exhausted());
    }
  }
}

TEST(LazyDistanceFieldTest, ReachableDoesNotGrowTheSearchAndGrowToSettlesBelowTheBound) {
  const Costmap costmap = Open(40, 40);
  const LazyDistanceField field(costmap, {0, 0}, {});
  EXPECT_TRUE(field.Reachable({39, 39}));
  EXPECT_FALSE(field.Reachable({40, 0}));
  EXPECT_FALSE(field.SettledCost({1, 0}).has_value());
  field.GrowTo(0.5);  // [m]: 10 cells of 0.05 m
  EXPECT_FALSE(field.exhausted());
  const DistanceField full = ComputeDistanceField(costmap, {0, 0}, {});
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) {
      const std::optional<float> settled = field.SettledCost({x, y});
      if (full.At({x, y}) < 0.5f - 1e-6f) {
        ASSERT_TRUE(settled.has_value());
        EXPECT_EQ(*settled, full.At({x, y}));
      } else if (full.At({x, y}) > 0.5f + 1e-6f) {
        EXPECT_FALSE(settled.has_value());
      }
    }
  }
  EXPECT_EQ(field.Cost({39, 39}), full.At({39, 39}));
}

TEST(LazyDistanceFieldTest, AnUnreachableCellReadFirstOrACompleteFieldAgreeWithTheFullField) {
  const Costmap costmap = RandomCostmap(31, 23, 5);
  const DistanceField full = ComputeDistanceField(costmap, {15, 11}, {});
  Cell unreachable{-1, -1};
  for (int64_t i = 0; i < costmap.geometry().cell_count(); ++i) {
    if (!full.Reachable(costmap.geometry().CellAt(i))) unreachable = costmap.geometry().CellAt(i);
  }
  ASSERT_TRUE(costmap.geometry().Contains(unreachable));
  // Before any Reachable(): the read drains the search, then every answer comes from it.
  const LazyDistanceField drained(costmap, {15, 11}, {});
  EXPECT_TRUE(std::isinf(drained.Cost(unreachable)));
  EXPECT_TRUE(drained.exhausted());
  const LazyDistanceField complete(costmap, {15, 11}, {});
  complete.Complete();
  EXPECT_TRUE(complete.exhausted());
  for (int64_t i = 0; i < costmap.geometry().cell_count(); ++i) {
    const Cell c = costmap.geometry().CellAt(i);
    for (const LazyDistanceField* field : {&drained, &complete}) {
      EXPECT_EQ(field->Reachable(c), full.Reachable(c));
      const float a = full.At(c), b = field->Cost(c);
      EXPECT_TRUE(a == b || (std::isinf(a) && std::isinf(b)));
      EXPECT_EQ(field->SettledCost(c).has_value(), full.Reachable(c));
    }
  }
}

TEST(LazyDistanceFieldTest, FromABlockedSourceOrWithoutOneEveryCellIsUnreachable) {
  const Costmap costmap = Draw({"#...", "...."});
  const LazyDistanceField blocked(costmap, {0, 0}, {});
  EXPECT_TRUE(blocked.has_source());
  EXPECT_FALSE(blocked.Reachable({1, 1}));
  EXPECT_TRUE(std::isinf(blocked.Cost({1, 1})));
  EXPECT_TRUE(blocked.exhausted());
  const LazyDistanceField none;
  EXPECT_FALSE(none.has_source());
  EXPECT_FALSE(none.Reachable({1, 1}));
  EXPECT_TRUE(std::isinf(none.Cost({1, 1})));
}

TEST(LazyDistanceFieldTest, InterleavedFieldsDoNotDisturbEachOther) {
  const Costmap costmap = RandomCostmap(30, 30, 9);
  const DistanceField a_full = ComputeDistanceField(costmap, {3, 3}, {});
  const DistanceField b_full = ComputeDistanceField(costmap, {25, 20}, {});
  LazyDistanceField a(costmap, {3, 3}, {});
  LazyDistanceField b(costmap, {25, 20}, {});
  for (int64_t i = 0; i < costmap.geometry().cell_count(); ++i) {
    const Cell c = costmap.geometry().CellAt(i);
    const float fa = a.Cost(c), fb = b.Cost(c);
    EXPECT_TRUE(fa == a_full.At(c) || (std::isinf(fa) && std::isinf(a_full.At(c))));
    EXPECT_TRUE(fb == b_full.At(c) || (std::isinf(fb) && std::isinf(b_full.At(c))));
    if (i == 100) {
      // A field moved and a new one made from the pool mid-way change nothing.
      LazyDistanceField moved = std::move(a);
      a = std::move(moved);
      const LazyDistanceField other(costmap, {10, 10}, {});
      other.GrowTo(1.0);
    }
  }
}

TEST(LazyDistanceFieldTest, SharedComponentsGiveTheSameAnswersAsAFieldsOwnFill) {
  for (uint32_t seed : {11u, 12u, 13u, 14u}) {
    const Costmap costmap = RandomCostmap(41, 33, seed);
    for (bool allow_unknown : {true, false}) {
      PlanOptions options;
      options.allow_unknown = allow_unknown;
      TraversableComponents components(costmap, options);
      std::vector<Cell> sources;
      for (int64_t i = 0; i < costmap.geometry().cell_count(); i += 97) {
        const Cell c = costmap.geometry().CellAt(i);
        if (costmap.IsTraversable(c, allow_unknown)) sources.push_back(c);
      }
      ASSERT_GE(sources.size(), 5u);
      for (const Cell s : sources) EXPECT_GE(components.Label(s), 1u);
      for (const Cell s : sources) {
        SCOPED_TRACE(::testing::Message() << "seed=" << seed << " source=" << s.x << "," << s.y);
        const DistanceField full = ComputeDistanceField(costmap, s, options);
        const LazyDistanceField own(costmap, s, options);
        const LazyDistanceField shared(costmap, s, options, &components);
        for (int64_t i = costmap.geometry().cell_count() - 1; i >= 0; --i) {
          const Cell c = costmap.geometry().CellAt(i);
          EXPECT_EQ(shared.Reachable(c), full.Reachable(c));
          EXPECT_EQ(shared.Reachable(c), own.Reachable(c));
          const float a = full.At(c), b = shared.Cost(c);
          EXPECT_TRUE(a == b || (std::isinf(a) && std::isinf(b)));
        }
        EXPECT_FALSE(shared.Reachable({-1, 0}));
      }
    }
  }
}

TEST(TraversableComponentsTest, LabelsOnlyWhatWasAskedForAndNothingBlocked) {
  // Two rooms split by a wall; the right one is never labelled.
  const Costmap costmap = Draw({"..#..", "..#..", "..#.."});
  TraversableComponents components(costmap, {});
  EXPECT_EQ(components.Label({2, 0}), 0u);  // a wall
  const uint32_t left = components.Label({0, 0});
  EXPECT_GE(left, 1u);
  EXPECT_EQ(components.Label({1, 2}), left);
  EXPECT_EQ(components.ComponentOf({1, 1}), left);
  EXPECT_EQ(components.ComponentOf({3, 1}), 0u);
  EXPECT_EQ(components.ComponentOf({2, 1}), 0u);
  const uint32_t right = components.Label({4, 2});
  EXPECT_NE(right, left);
  EXPECT_EQ(components.ComponentOf({3, 0}), right);
}

// Reset for a changed costmap labels as a fresh TraversableComponents would, whether it
// clears the few cells labelled or the whole array.
TEST(TraversableComponentsTest, AResetOneLabelsAsAFreshOneForTheNewCostmap) {
  const Costmap split = Draw({"..#..", "..#..", "..#.."});
  const Costmap open = Draw({"..#..", ".....", "..#.."});
  TraversableComponents reused(split, {});
  const uint32_t left = reused.Label({0, 0});
  EXPECT_NE(reused.Label({4, 2}), left);
  reused.Reset(open);
  EXPECT_EQ(reused.ComponentOf({0, 0}), 0u);  // forgotten
  EXPECT_EQ(reused.Label({0, 0}), 1u);
  EXPECT_EQ(reused.ComponentOf({4, 2}), 1u);  // one room now
  reused.Reset(split);
  TraversableComponents fresh(split, {});
  EXPECT_EQ(reused.Label({4, 0}), fresh.Label({4, 0}));
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 5; ++x) EXPECT_EQ(reused.ComponentOf({x, y}), fresh.ComponentOf({x, y}));
  }
  // One small room labelled in a large map: Reset clears just its cells.
  const std::vector<std::string> rows = {"####################", "#..#################",
                                         "#..#################", "####################"};
  const Costmap walls = Draw(rows);
  TraversableComponents small(walls, {});
  EXPECT_EQ(small.Label({1, 1}), 1u);
  EXPECT_EQ(small.ComponentOf({2, 2}), 1u);
  small.Reset(walls);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 20; ++x) EXPECT_EQ(small.ComponentOf({x, y}), 0u);
  }
  EXPECT_EQ(small.Label({2, 1}), 1u);
  // A large random costmap, labelled from many cells: Reset clears the whole array.
  const Costmap random = RandomCostmap(40, 30, 7);
  TraversableComponents big(random, {});
  for (int i = 0; i < 1200; i += 7) big.Label(random.geometry().CellAt(i));
  big.Reset(random);
  TraversableComponents again(random, {});
  for (int i = 0; i < 1200; ++i) EXPECT_EQ(big.ComponentOf(random.geometry().CellAt(i)), 0u);
  for (int i = 0; i < 1200; i += 11) {
    const Cell c = random.geometry().CellAt(i);
    EXPECT_EQ(big.Label(c), again.Label(c));
  }
}

TEST(LazyDistanceFieldTest, FieldsBuiltAndCompletedOnManyThreadsEqualTheFullFields) {
  // Buffers recycled through the process-wide pool across threads and grid sizes change no
  // cost.
  const Costmap small = RandomCostmap(23, 19, 21);
  const Costmap large = RandomCostmap(53, 47, 22);
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 6; ++round) {
        const Costmap& costmap = (round + t) % 2 == 0 ? small : large;
        const Cell source{costmap.geometry().width() / 2, costmap.geometry().height() / 2};
        if (!costmap.IsTraversable(source, true)) continue;
        const DistanceField full = ComputeDistanceField(costmap, source, {});
        const LazyDistanceField lazy(costmap, source, {});
        if (round % 3 == 0) lazy.Complete();
        for (int64_t i = 0; i < costmap.geometry().cell_count(); ++i) {
          const Cell c = costmap.geometry().CellAt(i);
          const float a = full.At(c), b = lazy.Cost(c);
          if (!(a == b || (std::isinf(a) && std::isinf(b)))) ++mismatches;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(mismatches.load(), 0);
}

}  // namespace
}  // namespace vorex
