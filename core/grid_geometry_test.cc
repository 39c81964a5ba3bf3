#include "core/grid_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace vorex {
namespace {

TEST(GridGeometryTest, CellOfMapsPointsToTheCellThatContainsThem) {
  const GridGeometry g(0.05, {-10.0, -10.0}, {384, 384});
  ASSERT_TRUE(g.CellOf({-10.0, -10.0}).has_value());
  EXPECT_EQ(*g.CellOf({-10.0, -10.0}), (Cell{0, 0}));
  EXPECT_EQ(*g.CellOf({-9.951, -9.999}), (Cell{0, 0}));
  EXPECT_EQ(*g.CellOf({-9.95, -9.95}), (Cell{1, 1}));
  EXPECT_EQ(*g.CellOf({0.0, 0.0}), (Cell{200, 200}));
  EXPECT_EQ(*g.CellOf({9.199, 9.199}), (Cell{383, 383}));
}

TEST(GridGeometryTest, CellOfReturnsNulloptOutsideTheGrid) {
  const GridGeometry g(0.1, {0.0, 0.0}, {10, 20});
  EXPECT_FALSE(g.CellOf({-0.001, 0.5}).has_value());
  EXPECT_FALSE(g.CellOf({0.5, -0.001}).has_value());
  EXPECT_FALSE(g.CellOf({1.0, 0.5}).has_value());  // the far edge belongs to no cell
  EXPECT_FALSE(g.CellOf({0.5, 2.0}).has_value());
  EXPECT_TRUE(g.CellOf({0.999, 1.999}).has_value());
  EXPECT_FALSE(g.CellOf({std::numeric_limits<double>::quiet_NaN(), 0.5}).has_value());
  EXPECT_FALSE(g.CellOf({std::numeric_limits<double>::infinity(), 0.5}).has_value());
}

TEST(GridGeometryTest, CenterOfIsTheMiddleOfTheCell) {
  const GridGeometry g(0.5, {1.0, 2.0}, {4, 4});
  EXPECT_DOUBLE_EQ(g.CenterOf({0, 0}).x, 1.25);
  EXPECT_DOUBLE_EQ(g.CenterOf({0, 0}).y, 2.25);
  EXPECT_DOUBLE_EQ(g.CenterOf({3, 1}).x, 2.75);
  EXPECT_DOUBLE_EQ(g.CenterOf({3, 1}).y, 2.75);
}

TEST(GridGeometryTest, CenterAndCellOfRoundTrip) {
  const GridGeometry g(0.03, {-15.1, -25.0}, {1006, 1674});
  for (int y = 0; y < g.height(); y += 97) {
    for (int x = 0; x < g.width(); x += 61) {
      const auto c = g.CellOf(g.CenterOf({x, y}));
      ASSERT_TRUE(c.has_value());
      EXPECT_EQ(*c, (Cell{x, y}));
    }
  }
}

TEST(GridGeometryTest, IndexIsRowMajorWithRowZeroFirst) {
  const GridGeometry g(1.0, {0.0, 0.0}, {7, 3});
  EXPECT_EQ(g.IndexOf({0, 0}), 0);
  EXPECT_EQ(g.IndexOf({6, 0}), 6);
  EXPECT_EQ(g.IndexOf({0, 1}), 7);
  EXPECT_EQ(g.CellAt(g.IndexOf({5, 2})), (Cell{5, 2}));
  EXPECT_EQ(g.cell_count(), 21);
}

TEST(GridGeometryTest, ExtentFollowsResolutionAndSize) {
  const GridGeometry g(0.05, {0.0, 0.0}, {604, 307});
  EXPECT_NEAR(g.width_m(), 30.2, 1e-9);
  EXPECT_NEAR(g.height_m(), 15.35, 1e-9);
  EXPECT_NEAR(g.max_corner().x, 30.2, 1e-9);
}

TEST(GridGeometryTest, UnboundedCellOfExtendsBeyondTheGrid) {
  const GridGeometry g(1.0, {0.0, 0.0}, {2, 2});
  EXPECT_EQ(g.UnboundedCellOf({-0.5, 3.5}), (Cell{-1, 3}));
  EXPECT_FALSE(g.Contains(g.UnboundedCellOf({-0.5, 3.5})));
}

TEST(GridGeometryTest, CenterAtTakesFractionalIndices) {
  const GridGeometry g(0.5, {1.0, 2.0}, {4, 4});
  EXPECT_EQ(g.CenterAt(3.0, 1.0), g.CenterOf({3, 1}));
  EXPECT_DOUBLE_EQ(g.CenterAt(0.5, 1.5).x, 1.5);  // between the centres of cells 0 and 1
  EXPECT_DOUBLE_EQ(g.CenterAt(0.5, 1.5).y, 3.0);
}

TEST(GridGeometryTest, CornerOfIsTheCellsCornerNearestTheOrigin) {
  const GridGeometry g(0.25, {-1.0, 3.0}, {8, 8});
  EXPECT_EQ(g.CornerOf({0, 0}), (Point2{-1.0, 3.0}));
  EXPECT_EQ(g.CornerOf({4, 2}), (Point2{0.0, 3.5}));
  EXPECT_EQ(g.CornerOf({-2, 9}), (Point2{-1.5, 5.25}));  // outside the grid too
  EXPECT_EQ(*g.CellOf(g.CornerOf({4, 2})), (Cell{4, 2}));
}

TEST(GridGeometryTest, GridPointOfMeasuresFromTheOriginInCells) {
  const GridGeometry g(0.5, {1.0, -2.0}, {4, 4});
  const GridPoint q = g.GridPointOf({2.25, -1.0});
  EXPECT_DOUBLE_EQ(q.x, 2.5);
  EXPECT_DOUBLE_EQ(q.y, 2.0);
  EXPECT_DOUBLE_EQ(g.GridPointOf({0.0, -3.0}).x, -2.0);
  // The same arithmetic as CellOf: its floor is the cell.
  const Point2 p{1.7, -0.3};
  EXPECT_EQ((Cell{static_cast<int>(std::floor(g.GridPointOf(p).x)),
                  static_cast<int>(std::floor(g.GridPointOf(p).y))}),
            *g.CellOf(p));
}

TEST(GridGeometryTest, CellCountsOfALengthFloorCeilOrRound) {
  const GridGeometry g(0.1, {0.0, 0.0}, {10, 10});
  EXPECT_EQ(g.FloorCells(0.35), 3);
  EXPECT_EQ(g.CeilCells(0.35), 4);
  EXPECT_EQ(g.RoundCells(0.35), 3);  // 0.35 / 0.1 is 3.4999999999999996
  EXPECT_EQ(g.RoundCells(0.36), 4);
  EXPECT_EQ(g.FloorCells(-0.05), -1);
  EXPECT_EQ(g.CeilCells(-0.05), 0);
  EXPECT_EQ(g.RoundCells(-0.05), -1);  // halves away from zero
  EXPECT_EQ(g.FloorCells(0.3), 2);     // 0.3 / 0.1 is 2.9999999999999996
  EXPECT_EQ(g.CeilCells(0.3), 3);
  EXPECT_EQ(g.CeilCells(0.0), 0);
}

TEST(GridGeometryTest, LengthAndAreaOfCells) {
  const GridGeometry g(0.05, {3.0, 4.0}, {10, 10});
  EXPECT_DOUBLE_EQ(g.LengthOf(4), 0.2);
  EXPECT_DOUBLE_EQ(g.LengthOf(-2.5), -0.125);
  EXPECT_DOUBLE_EQ(g.AreaOf(400), 1.0);
  EXPECT_EQ(g.AreaOf(0), 0.0);
}

TEST(GridGeometryTest, BoxAroundHoldsTheDiscsSquareClippedToTheGrid) {
  const GridGeometry g(1.0, {0.0, 0.0}, {10, 8});
  EXPECT_EQ(g.UnboundedBoxAround({5.5, 4.5}, 1.0), (CellBox{4, 3, 7, 6}));
  EXPECT_EQ(g.BoxAround({5.5, 4.5}, 1.0), (CellBox{4, 3, 7, 6}));
  EXPECT_EQ(g.UnboundedBoxAround({0.5, 7.5}, 2.0), (CellBox{-2, 5, 3, 10}));
  EXPECT_EQ(g.BoxAround({0.5, 7.5}, 2.0), (CellBox{0, 5, 3, 8}));
  // A point on a border belongs to the cell above/right of it, as in CellOf.
  EXPECT_EQ(g.BoxAround({5.0, 4.0}, 1.0), (CellBox{4, 3, 7, 6}));
  EXPECT_TRUE(g.BoxAround({-5.0, 4.0}, 1.0).empty());
}

TEST(GridGeometryTest, BoxBetweenBordersSnapsARectangleToTheNearestGridLines) {
  const GridGeometry g(0.1, {-1.0, 0.0}, {40, 20});
  // x from -0.76 (2.4 cells from the origin, to line 2) to 0.27 (12.7, to line 13).
  EXPECT_EQ(g.BoxBetweenBorders({-0.76, 0.5}, {0.27, 0.66}), (CellBox{2, 5, 13, 7}));
  EXPECT_EQ(g.BoxBetweenBorders({-2.0, -1.0}, {10.0, 0.1}), (CellBox{-10, -10, 110, 1}));
  EXPECT_TRUE(g.BoxBetweenBorders({0.0, 0.5}, {0.04, 0.9}).empty());
}

}  // namespace
}  // namespace vorex
