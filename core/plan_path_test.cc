// PlanPath against a plain A* written the obvious way (std::push_heap over (key, tie, index)
// entries, as PlanPath was first written): the optimised open list must give the same path,
// cell for cell, and the same cost, bit for bit, on maps full of ties, costs and unknown cells.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "core/astar.h"
#include "core/grid_search.h"

namespace vorex {
namespace {

struct Entry {
  int64_t key;
  float tie;
  int32_t index;
};
bool ExpandsLater(const Entry& a, const Entry& b) {
  if (a.key != b.key) return a.key > b.key;
  if (a.tie != b.tie) return a.tie > b.tie;
  return a.index > b.index;
}
double Octile(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  return std::max(dx, dy) + (std::numbers::sqrt2 - 1.0) * std::min(dx, dy);
}

// The reference: PlanPath's contract with a std::push_heap open list and fresh arrays.
PlanResult ReferencePlan(const Costmap& costmap, Cell start, Cell goal,
                         const PlanOptions& options) {
  PlanResult result;
  if (!costmap.IsTraversable(start, options.allow_unknown)) {
    result.status = PlanStatus::kStartBlocked;
    return result;
  }
  if (!costmap.IsTraversable(goal, options.allow_unknown)) {
    result.status = PlanStatus::kGoalBlocked;
    return result;
  }
  if (start == goal) {
    result.status = PlanStatus::kFound;
    result.cells = {start};
    return result;
  }
  const GridGeometry& geometry = costmap.geometry();
  const int width = geometry.width();
  const double resolution = geometry.resolution();
  const grid_search::MoveModel moves(costmap, options);
  const size_t n = static_cast<size_t>(geometry.cell_count());
  std::vector<double> g(n, std::numeric_limits<double>::infinity());
  std::vector<int32_t> parent(n, -1);
  std::vector<bool> closed(n, false);
  std::vector<Entry> heap;
  const int64_t goal_index = geometry.IndexOf(goal);
  const int64_t start_index = geometry.IndexOf(start);
  const double h0 = resolution * Octile(goal.x - start.x, goal.y - start.y);
  g[start_index] = 0.0;
  heap.push_back({grid_search::Key(h0), static_cast<float>(h0), static_cast<int32_t>(start_index)});
  bool reached = false;
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), ExpandsLater);
    const int64_t i = heap.back().index;
    heap.pop_back();
    if (closed[i]) continue;
    if (i == goal_index) {
      reached = true;
      break;
    }
    closed[i] = true;
    const int x = static_cast<int>(i % width), y = static_cast<int>(i / width);
    moves.ForEachMove(x, y, i, [&](int64_t next, int k, double step) {
      if (closed[next]) return;
      const double g_next = g[i] + step;
      if (g_next >= g[next]) return;
      g[next] = g_next;
      parent[next] = static_cast<int32_t>(i);
      const double h = resolution * Octile(goal.x - x - grid_search::kEightNeighbours[k].dx,
                                           goal.y - y - grid_search::kEightNeighbours[k].dy);
      heap.push_back(
          {grid_search::Key(g_next + h), static_cast<float>(h), static_cast<int32_t>(next)});
      std::push_heap(heap.begin(), heap.end(), ExpandsLater);
    });
  }
  if (!reached) {
    result.status = PlanStatus::kNoPath;
    return result;
  }
  for (int64_t i = goal_index; i >= 0; i = parent[i]) result.cells.push_back(geometry.CellAt(i));
  std::reverse(result.cells.begin(), result.cells.end());
  result.status = PlanStatus::kFound;
  result.cost_m = g[goal_index];
  return result;
}

// A seeded map: mostly free with runs of equal costs (many equal-cost paths), walls, unknown.
Costmap RandomCostmap(uint64_t seed, int width, int height) {
  std::mt19937_64 rng(seed);
  const GridGeometry geometry(0.05, {0.0, 0.0}, {width, height});
  std::vector<uint8_t> cost(static_cast<size_t>(geometry.cell_count()), Costmap::kFree);
  std::uniform_int_distribution<int> kind(0, 99);
  for (uint8_t& c : cost) {
    const int k = kind(rng);
    if (k < 8)
      c = Costmap::kLethal;
    else if (k < 12)
      c = Costmap::kInscribed;
    else if (k < 22)
      c = Costmap::kNoInformation;
    else if (k < 30)
      c = static_cast<uint8_t>(25 * (k % 5));
  }
  return Costmap(geometry, std::move(cost));
}

TEST(PlanPathTest, GivesThePlainHeapAStarsPathAndCostOnRandomMaps) {
  int found = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const Costmap costmap = RandomCostmap(seed, 60 + static_cast<int>(seed), 45);
    std::mt19937_64 rng(seed + 100);
    std::uniform_int_distribution<int> x(0, costmap.geometry().width() - 1);
    std::uniform_int_distribution<int> y(0, costmap.geometry().height() - 1);
    for (int trial = 0; trial < 10; ++trial) {
      PlanOptions options;
      options.allow_unknown = trial % 3 != 0;
      options.cost_weight = trial % 4 == 0 ? 0.0 : 0.01 * (trial % 4);
      const Cell start{x(rng), y(rng)}, goal{x(rng), y(rng)};
      const PlanResult want = ReferencePlan(costmap, start, goal, options);
      const PlanResult got = PlanPath(costmap, start, goal, options);
      ASSERT_EQ(got.status, want.status) << seed << " " << trial;
      EXPECT_EQ(got.cells, want.cells) << seed << " " << trial;
      EXPECT_EQ(got.cost_m, want.cost_m) << seed << " " << trial;
      found += got.status == PlanStatus::kFound && got.cells.size() > 10;
    }
  }
  EXPECT_GT(found, 20);  // the comparison covers long paths, not only blocked ends
}

TEST(PlanPathTest, ConnectedSaysWhetherPlanPathFindsAPath) {
  int found = 0, not_found = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const Costmap costmap = RandomCostmap(seed, 50 + static_cast<int>(seed), 40);
    std::mt19937_64 rng(seed + 300);
    // Cells outside the grid too.
    std::uniform_int_distribution<int> x(-2, costmap.geometry().width() + 1);
    std::uniform_int_distribution<int> y(-2, costmap.geometry().height() + 1);
    for (int trial = 0; trial < 40; ++trial) {
      PlanOptions options;
      options.allow_unknown = trial % 2 == 0;
      const Cell start{x(rng), y(rng)};
      const Cell goal = trial % 10 == 0 ? start : Cell{x(rng), y(rng)};
      const bool want = PlanPath(costmap, start, goal, options).status == PlanStatus::kFound;
      EXPECT_EQ(Connected(costmap, start, goal, options), want) << seed << " " << trial;
      EXPECT_EQ(Connected(costmap, goal, start, options), want) << seed << " " << trial;
      (want ? found : not_found) += 1;
    }
  }
  // Both answers are covered, not only blocked ends.
  EXPECT_GT(found, 50);
  EXPECT_GT(not_found, 50);
  // On one grid and then a larger one, the marks of earlier calls mislead no later call.
  const Costmap small = RandomCostmap(5, 30, 20);
  const Costmap large = RandomCostmap(6, 80, 60);
  for (const Costmap* c : {&small, &large, &small}) {
    for (int k = 0; k < 20; ++k) {
      const Cell a{k % c->geometry().width(), (3 * k) % c->geometry().height()};
      const Cell b{(7 * k + 3) % c->geometry().width(), (k + 5) % c->geometry().height()};
      EXPECT_EQ(Connected(*c, a, b, {}), PlanPath(*c, a, b, {}).status == PlanStatus::kFound);
    }
  }
}

// The coordinator's check: one TraversableComponents per costmap, labelled from the starts as
// they come, answers Connected for every pair (what Coordinator::Check asks).
TEST(PlanPathTest, ComponentsLabelledOnceAnswerAsConnected) {
  int found = 0, not_found = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const Costmap costmap = RandomCostmap(seed, 50 + static_cast<int>(seed), 40);
    const GridGeometry& g = costmap.geometry();
    for (const bool allow_unknown : {false, true}) {
      PlanOptions options;
      options.allow_unknown = allow_unknown;
      TraversableComponents components(costmap, options);
      std::mt19937_64 rng(seed + 500);
      std::uniform_int_distribution<int> x(0, g.width() - 1);
      std::uniform_int_distribution<int> y(0, g.height() - 1);
      for (int trial = 0; trial < 60; ++trial) {
        const Cell start{x(rng), y(rng)};
        const Cell goal = trial % 10 == 0 ? start : Cell{x(rng), y(rng)};
        const uint32_t label = components.Label(start);
        const bool got = label != 0 && components.ComponentOf(goal) == label;
        const bool want = Connected(costmap, start, goal, options);
        EXPECT_EQ(got, want) << seed << " " << trial;
        (want ? found : not_found) += 1;
      }
    }
  }
  EXPECT_GT(found, 100);
  EXPECT_GT(not_found, 100);
}

TEST(PlanPathTest, GivesThePlainHeapAStarsPathOnAnOpenGridFullOfTies) {
  const GridGeometry geometry(0.03, {0.0, 0.0}, {150, 120});
  const Costmap costmap(geometry, std::vector<uint8_t>(geometry.cell_count(), Costmap::kFree));
  const PlanOptions options;
  for (const Cell goal : {Cell{149, 119}, Cell{140, 3}, Cell{75, 60}, Cell{0, 119}}) {
    const PlanResult want = ReferencePlan(costmap, {2, 5}, goal, options);
    const PlanResult got = PlanPath(costmap, {2, 5}, goal, options);
    ASSERT_EQ(got.status, PlanStatus::kFound);
    EXPECT_EQ(got.cells, want.cells);
    EXPECT_EQ(got.cost_m, want.cost_m);
  }
}

}  // namespace
}  // namespace vorex
