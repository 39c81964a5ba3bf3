#include "core/grid_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace vorex {
namespace {

using grid_search::FloodFill;
using grid_search::kEightNeighbours;
using grid_search::kFourNeighbours;
using grid_search::kFourNeighboursWestFirst;
using grid_search::Offset;

std::pair<int, int> AsPair(Offset o) { return {o.dx, o.dy}; }

TEST(GridSearchTest, NeighbourSetsAreTheUnitMovesOrthogonalFirst) {
  std::set<std::pair<int, int>> eight;
  for (const Offset o : kEightNeighbours) {
    EXPECT_TRUE(std::abs(o.dx) <= 1 && std::abs(o.dy) <= 1 && (o.dx != 0 || o.dy != 0));
    eight.insert(AsPair(o));
  }
  EXPECT_EQ(eight.size(), 8u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(AsPair(kEightNeighbours[k]), AsPair(kFourNeighbours[k]));
    EXPECT_EQ(std::abs(kFourNeighbours[k].dx) + std::abs(kFourNeighbours[k].dy), 1);
  }
  // Diagonal k passes orthogonals k - 4 and (k - 3) % 4 (the no-corner-cutting rule).
  for (int k = 4; k < 8; ++k) {
    const Offset a = kEightNeighbours[k - 4];
    const Offset b = kEightNeighbours[(k - 3) % 4];
    EXPECT_EQ(AsPair(kEightNeighbours[k]), std::make_pair(a.dx + b.dx, a.dy + b.dy)) << k;
  }
  std::set<std::pair<int, int>> four, west_first;
  for (const Offset o : kFourNeighbours) four.insert(AsPair(o));
  for (const Offset o : kFourNeighboursWestFirst) west_first.insert(AsPair(o));
  EXPECT_EQ(four, west_first);
  EXPECT_EQ(AsPair(kFourNeighboursWestFirst[0]), std::make_pair(-1, 0));
}

TEST(GridSearchTest, MoveLengthsAreOneCellOrItsDiagonal) {
  const std::array<double, 8> length = grid_search::MoveLengths(0.05);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(length[k], 0.05);
  for (int k = 4; k < 8; ++k) EXPECT_EQ(length[k], 0.05 * std::numbers::sqrt2);
  EXPECT_EQ(grid_search::MoveLength(0.1, false), 0.1);
  EXPECT_EQ(grid_search::MoveLength(0.1, true), 0.1 * std::numbers::sqrt2);
}

TEST(GridSearchTest, StepWeightsGrowWithCostAndForbidInscribedLethalAndUnknown) {
  PlanOptions options;
  options.cost_weight = 0.01;
  options.allow_unknown = false;
  const std::array<float, 256> w = grid_search::StepWeights(options);
  EXPECT_EQ(w[Costmap::kFree], 1.0f);
  EXPECT_EQ(w[100], static_cast<float>(1.0 + 0.01 * 100));
  EXPECT_EQ(w[252], static_cast<float>(1.0 + 0.01 * 252));
  EXPECT_LT(w[Costmap::kInscribed], 0.0f);
  EXPECT_LT(w[Costmap::kLethal], 0.0f);
  EXPECT_LT(w[Costmap::kNoInformation], 0.0f);

  options.allow_unknown = true;
  options.unknown_cost = 400;  // clamped to 252
  EXPECT_EQ(grid_search::StepWeights(options)[Costmap::kNoInformation], w[252]);
  EXPECT_LT(grid_search::StepWeights(options)[Costmap::kInscribed], 0.0f);
}

TEST(GridSearchTest, KeyIsLlroundOfTheQuantisedCost) {
  for (const double cost : {0.0, 0.4e-9, 0.5e-9, 1.5e-9, 2.5e-9, 0.3, 1234.56789, 1e9}) {
    EXPECT_EQ(grid_search::Key(cost), std::llround(cost / grid_search::kKeyQuantum)) << cost;
  }
  EXPECT_EQ(grid_search::Key(-2.5e-9), std::llround(-2.5e-9 / grid_search::kKeyQuantum));
  // Sums equal in exact arithmetic tie despite rounding.
  EXPECT_NE(0.1 + 0.2, 0.3);
  EXPECT_EQ(grid_search::Key(0.1 + 0.2), grid_search::Key(0.3));
}

// Costmap "rows" drawn top row first: '.' free, '#' lethal, 'i' inscribed, '?' unknown.
Costmap DrawCostmap(const std::vector<std::string>& rows, double resolution) {
  const int h = static_cast<int>(rows.size());
  const int w = static_cast<int>(rows[0].size());
  const GridGeometry g(resolution, {0.0, 0.0}, {w, h});
  std::vector<uint8_t> cost(static_cast<size_t>(g.cell_count()));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const char c = rows[h - 1 - y][x];
      cost[g.IndexOf({x, y})] = c == '#'   ? Costmap::kLethal
                                : c == 'i' ? Costmap::kInscribed
                                : c == '?' ? Costmap::kNoInformation
                                           : Costmap::kFree;
    }
  }
  return Costmap(g, std::move(cost));
}

struct Step {
  int64_t next;
  int k;
  double cost;
};

std::vector<Step> MovesOutOf(const Costmap& costmap, const PlanOptions& options, Cell c) {
  const grid_search::MoveModel moves(costmap, options);
  std::vector<Step> steps;
  moves.ForEachMove(c.x, c.y, costmap.geometry().IndexOf(c), [&](int64_t next, int k, double s) {
    steps.push_back({next, k, s});
  });
  return steps;
}

TEST(GridSearchTest, MoveModelVisitsOrthogonalsThenDiagonalsWithWeightedLengths) {
  const Costmap open = DrawCostmap({"...", "...", "..."}, 0.1);
  PlanOptions options;
  const std::vector<Step> steps = MovesOutOf(open, options, {1, 1});
  ASSERT_EQ(steps.size(), 8u);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(steps[k].k, k);
    const Cell to{1 + kEightNeighbours[k].dx, 1 + kEightNeighbours[k].dy};
    EXPECT_EQ(steps[k].next, open.geometry().IndexOf(to));
    EXPECT_EQ(steps[k].cost, grid_search::MoveLengths(0.1)[k]);  // weight 1 on free cells
  }
  // At a corner of the grid only the three moves inside it remain.
  EXPECT_EQ(MovesOutOf(open, options, {0, 0}).size(), 3u);
}

TEST(GridSearchTest, MoveModelDoesNotCutCornersOrEnterForbiddenCells) {
  // The cell east of the centre is lethal: the move there and both diagonals past it go.
  const Costmap map = DrawCostmap({"...", ".#.", "..."}, 0.1);
  // Moves out of (0, 1), west of the lethal centre.
  PlanOptions options;
  std::vector<int> ks;
  for (const Step& s : MovesOutOf(map, options, {0, 1})) ks.push_back(s.k);
  EXPECT_EQ(ks, (std::vector<int>{1, 3}));  // +y and -y only; the diagonals pass the centre

  const Costmap unknown = DrawCostmap({"...", ".?.", "..."}, 0.1);
  options.allow_unknown = false;
  EXPECT_EQ(MovesOutOf(unknown, options, {0, 1}).size(), 2u);
  options.allow_unknown = true;
  options.unknown_cost = 50;
  const std::vector<Step> through = MovesOutOf(unknown, options, {0, 1});
  ASSERT_EQ(through.size(), 5u);  // +x, +y, -y, then (1, 1) and (1, -1)
  EXPECT_EQ(through[0].cost, 0.1 * static_cast<float>(1.0 + options.cost_weight * 50));

  const grid_search::MoveModel moves(map, options);
  EXPECT_EQ(moves.min_step(), 0.1);
  EXPECT_EQ(moves.max_step(),
            0.1 * std::numbers::sqrt2 * static_cast<float>(1.0 + options.cost_weight * 252));
}

// The cells of a 5 x 4 grid drawn top row first that FloodFill reaches from "seed" over '.'.
std::vector<int32_t> Fill(const std::vector<std::string>& rows, Cell seed,
                          const std::array<Offset, 4>& neighbours = kFourNeighbours) {
  const int h = static_cast<int>(rows.size());
  const int w = static_cast<int>(rows[0].size());
  const GridGeometry g(1.0, {0.0, 0.0}, {w, h});
  std::vector<uint8_t> seen(static_cast<size_t>(g.cell_count()), 0);
  std::vector<int32_t> queue = {static_cast<int32_t>(g.IndexOf(seed))};
  seen[queue[0]] = 1;
  FloodFill(
      g.size(), queue,
      [&](int32_t, int32_t j) {
        const Cell c = g.CellAt(j);
        if (seen[j] || rows[h - 1 - c.y][c.x] != '.') return false;
        seen[j] = 1;
        return true;
      },
      neighbours);
  return queue;
}

TEST(GridSearchTest, FloodFillReachesThe4ConnectedRegionBreadthFirst) {
  const std::vector<std::string> rows = {
      "..#..",
      "..#.#",
      "##...",
      "#.#..",
  };
  // Row-major indices, row 0 at the bottom: (3, 0) is 3, (3, 1) is 8, ...
  const std::vector<int32_t> reached = Fill(rows, {3, 0});
  EXPECT_EQ(reached, (std::vector<int32_t>{3, 4, 8, 9, 13, 7, 18, 19}));
  // (1, 0) touches the region only diagonally.
  EXPECT_EQ(Fill(rows, {1, 0}), (std::vector<int32_t>{1}));
  // The west-first order reaches the same cells in another order.
  std::vector<int32_t> west = Fill(rows, {3, 0}, kFourNeighboursWestFirst);
  EXPECT_NE(west, reached);
  std::sort(west.begin(), west.end());
  std::vector<int32_t> sorted = reached;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(west, sorted);
}

TEST(GridSearchTest, FloodFillWithEightNeighboursCrossesDiagonals) {
  const GridGeometry g(1.0, {0.0, 0.0}, {3, 3});
  // A diagonal line (0,0), (1,1), (2,2) and the lone cell (2, 0).
  const std::set<int32_t> marked = {0, 4, 8, 2};
  std::vector<uint8_t> seen(9, 0);
  std::vector<int32_t> queue = {0};
  seen[0] = 1;
  std::vector<std::pair<int32_t, int32_t>> calls;
  FloodFill(
      g.size(), queue,
      [&](int32_t i, int32_t j) {
        calls.emplace_back(i, j);
        if (seen[j] || !marked.contains(j)) return false;
        seen[j] = 1;
        return true;
      },
      kEightNeighbours);
  EXPECT_EQ(queue, (std::vector<int32_t>{0, 4, 8, 2}));
  // Only in-grid neighbours are offered: cell 0 has 3 of them.
  EXPECT_EQ(std::count_if(calls.begin(), calls.end(), [](auto c) { return c.first == 0; }), 3);
}

TEST(GridSearchTest, FloodFillWithoutSeedsVisitsNothing) {
  std::vector<int64_t> queue;
  int calls = 0;
  FloodFill(GridSize{4, 4}, queue, [&](int64_t, int64_t) { return ++calls > 0; });
  EXPECT_TRUE(queue.empty());
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace vorex
