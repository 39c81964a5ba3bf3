#include "core/cell_grid.h"

#include <gtest/gtest.h>

namespace vorex {
namespace {

const GridGeometry kMap(0.5, Point2{-2.0, 1.0}, GridSize{10, 6});  // 10 x 6 cells of 0.5 m

TEST(CellGridTest, CoversTheRunsBoundingBoxWithTheRunsInside) {
  const DecisionCell cell = DecisionCell::Geodesic({{3, 1}, {4, 1}, {6, 3}, {2, 2}});
  const std::optional<OccupancyGrid> grid = CellGridOf(cell.runs, kMap);
  ASSERT_TRUE(grid.has_value());
  // Box x in [2, 7), y in [1, 4): the origin is cell (2, 1)'s outer corner.
  EXPECT_EQ(grid->geometry(), GridGeometry(0.5, Point2{-1.0, 1.5}, GridSize{5, 3}));
  int inside = 0;
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 5; ++x) {
      const Cell map_cell{x + 2, y + 1};
      const int8_t want = cell.Contains(map_cell) ? kCellGridInside : kCellGridOutside;
      EXPECT_EQ(grid->At(Cell{x, y}), want) << x << "," << y;
      inside += grid->At(Cell{x, y}) == kCellGridInside;
    }
  }
  EXPECT_EQ(inside, 4);
  // The same world point is the same cell in both grids.
  EXPECT_EQ(grid->geometry().CellOf(kMap.CenterOf({6, 3})), (Cell{4, 2}));
}

TEST(CellGridTest, OneCellIsAOneByOneGrid) {
  const std::vector<CellRun> runs = {{5, 9, 10}};
  const std::optional<OccupancyGrid> grid = CellGridOf(runs, kMap);
  ASSERT_TRUE(grid.has_value());
  EXPECT_EQ(grid->geometry(), GridGeometry(0.5, Point2{2.5, 3.5}, GridSize{1, 1}));
  EXPECT_EQ(grid->data(), std::vector<int8_t>{kCellGridInside});
}

TEST(CellGridTest, DropsThePartsOfRunsOutsideTheMap) {
  const std::vector<CellRun> runs = {{-1, 0, 3}, {0, -4, 2}, {6, 0, 3}, {2, 8, 14}};
  const std::optional<OccupancyGrid> grid = CellGridOf(runs, kMap);
  ASSERT_TRUE(grid.has_value());
  EXPECT_EQ(grid->geometry(), GridGeometry(0.5, Point2{-2.0, 1.0}, GridSize{10, 3}));
  EXPECT_EQ(grid->At({0, 0}), kCellGridInside);
  EXPECT_EQ(grid->At({1, 0}), kCellGridInside);
  EXPECT_EQ(grid->At({2, 0}), kCellGridOutside);
  EXPECT_EQ(grid->At({8, 2}), kCellGridInside);
  EXPECT_EQ(grid->At({9, 2}), kCellGridInside);
  EXPECT_EQ(grid->At({0, 1}), kCellGridOutside);
}

TEST(CellGridTest, NoCellsGiveNoGrid) {
  EXPECT_FALSE(CellGridOf({}, kMap).has_value());
  const std::vector<CellRun> outside = {{7, 0, 3}, {1, 10, 12}};
  EXPECT_FALSE(CellGridOf(outside, kMap).has_value());
}

}  // namespace
}  // namespace vorex
