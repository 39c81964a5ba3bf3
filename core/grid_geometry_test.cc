#include "core/grid_geometry.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace vorex
