#include "policy/action_transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace vorex {
namespace {

constexpr double kPi = std::numbers::pi;

// A 10 m x 10 m costmap at 0.1 m/cell, every cell "cost".
Costmap UniformCostmap(uint8_t cost = Costmap::kFree) {
  const GridGeometry g(0.1, {0.0, 0.0}, {100, 100});
  return Costmap(g, std::vector<uint8_t>(static_cast<size_t>(g.cell_count()), cost));
}

void SetColumn(Costmap& costmap, int x, uint8_t cost) {
  std::vector<uint8_t> data = costmap.data();
  const GridGeometry g = costmap.geometry();
  for (int y = 0; y < g.height(); ++y) data[g.IndexOf({x, y})] = cost;
  costmap = Costmap(g, std::move(data));
}

// "n" beams over [-pi, pi) (a full circle), every beam "range" [m], max range 5 m.
LaserScan CircleScan(int n, double range) {
  LaserScan scan;
  scan.angle_min = -kPi;
  scan.angle_increment = 2.0 * kPi / n;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  scan.ranges.assign(static_cast<size_t>(n), static_cast<float>(range));
  return scan;
}

std::vector<int> Feasible(const LaserScan& scan) {
  const std::vector<bool> f = FeasibleBeams(scan, ActionConfig{});
  std::vector<int> out;
  for (size_t i = 0; i < f.size(); ++i) {
    if (f[i]) out.push_back(static_cast<int>(i));
  }
  return out;
}

TEST(ActionTransformTest, MapsExtremesToFullTurnAndDistanceRange) {
  const ActionConfig config;
  const DecodedAction low = DecodeAction({-1.0, -1.0}, config);
  EXPECT_DOUBLE_EQ(low.relative_direction, -kPi);
  EXPECT_DOUBLE_EQ(low.distance, 0.5);
  const DecodedAction high = DecodeAction({1.0, 1.0}, config);
  EXPECT_DOUBLE_EQ(high.relative_direction, kPi);
  EXPECT_DOUBLE_EQ(high.distance, 4.0);
  const DecodedAction mid = DecodeAction({0.0, 0.0}, config);
  EXPECT_DOUBLE_EQ(mid.relative_direction, 0.0);
  EXPECT_DOUBLE_EQ(mid.distance, 2.25);
  const DecodedAction outside = DecodeAction({3.0, -7.0}, config);
  EXPECT_DOUBLE_EQ(outside.relative_direction, kPi);
  EXPECT_DOUBLE_EQ(outside.distance, 0.5);
}

TEST(ActionTransformTest, NanActionsCountAsZero) {
  const DecodedAction d = DecodeAction({std::nan(""), std::nan("")}, ActionConfig{});
  EXPECT_DOUBLE_EQ(d.relative_direction, 0.0);
  EXPECT_DOUBLE_EQ(d.distance, 2.25);
  const Costmap costmap = UniformCostmap();
  const ActionResult r =
      TransformAction({std::nan(""), std::nan("")}, {5.0, 5.0, 0.0}, nullptr, nullptr, costmap, {});
  EXPECT_NEAR(r.target.x, 7.25, 1e-9);
  EXPECT_NEAR(r.target.y, 5.0, 1e-9);
}

TEST(ActionTransformTest, MaxRangeBeamsAreFeasible) {
  LaserScan scan = CircleScan(16, 4.8);  // neighbours differ by 0.2 m at most: no discontinuity
  scan.ranges[3] = 5.0f;
  scan.ranges[9] = INFINITY;
  EXPECT_EQ(Feasible(scan), (std::vector<int>{3, 9}));
}

TEST(ActionTransformTest, DetectsRangeDiscontinuitiesOnBothSides) {
  LaserScan scan = CircleScan(16, 2.0);
  scan.ranges[5] = 1.4f;   // 0.6 m jump on both sides
  scan.ranges[11] = 1.7f;  // 0.3 m: not a discontinuity
  EXPECT_EQ(Feasible(scan), (std::vector<int>{4, 5, 6}));
}

TEST(ActionTransformTest, FullCircleScanWrapsLastBeamToFirst) {
  LaserScan scan = CircleScan(16, 2.0);
  scan.ranges[0] = 1.0f;
  EXPECT_EQ(Feasible(scan), (std::vector<int>{0, 1, 15}));
  // A partial scan does not wrap.
  scan.angle_increment = 0.1;
  EXPECT_EQ(Feasible(scan), (std::vector<int>{0, 1}));
}

TEST(ActionTransformTest, SnapsToTheNearestMaxRangeBeam) {
  // 720 beams over [-pi, pi): beam 540 points left (+pi/2), beam 180 right (-pi/2).
  LaserScan scan = CircleScan(720, 4.8);
  scan.ranges[540] = 5.0f;
  scan.ranges[180] = 5.0f;
  const Costmap costmap = UniformCostmap();
  // a[0] = 0.4: 72 degrees left of the heading, nearer +90 than -90.
  const ActionResult r =
      TransformAction({0.4, -1.0}, {5.0, 5.0, 0.0}, &scan, nullptr, costmap, ActionConfig{});
  EXPECT_TRUE(r.snapped);
  EXPECT_EQ(r.beam, 540);
  EXPECT_NEAR(r.direction, kPi / 2, 1e-9);
  EXPECT_NEAR(r.target.x, 5.0, 1e-9);
  EXPECT_NEAR(r.target.y, 5.5, 1e-9);
  // The beam directions turn with the robot: facing +y, beam 180 points along +x.
  const ActionResult turned =
      TransformAction({-0.4, -1.0}, {5.0, 5.0, kPi / 2}, &scan, nullptr, costmap, ActionConfig{});
  EXPECT_EQ(turned.beam, 180);
  EXPECT_NEAR(turned.target.x, 5.5, 1e-9);
  EXPECT_NEAR(turned.target.y, 5.0, 1e-9);
}

TEST(ActionTransformTest, KeepsTheRawDirectionWhenNoBeamIsFeasible) {
  const LaserScan scan = CircleScan(720, 2.0);
  const Costmap costmap = UniformCostmap();
  const ActionResult r =
      TransformAction({0.25, -1.0}, {5.0, 5.0, 0.0}, &scan, nullptr, costmap, ActionConfig{});
  EXPECT_FALSE(r.snapped);
  EXPECT_EQ(r.beam, -1);
  EXPECT_NEAR(r.direction, kPi / 4, 1e-12);
  EXPECT_NEAR(r.target.x, 5.0 + 0.5 * std::cos(kPi / 4), 1e-9);
  EXPECT_NEAR(r.target.y, 5.0 + 0.5 * std::sin(kPi / 4), 1e-9);
}

TEST(ActionTransformTest, CellClampPutsTheTargetInsideThePolygonOnTheRay) {
  const Polygon cell{{{4.0, 4.0}, {6.0, 4.0}, {6.0, 6.0}, {4.0, 6.0}}};
  const Costmap costmap = UniformCostmap();
  // 4 m straight ahead leaves the cell at x = 6.
  const ActionResult r =
      TransformAction({0.0, 1.0}, {5.0, 5.0, 0.0}, nullptr, &cell, costmap, ActionConfig{});
  EXPECT_TRUE(r.clamped_to_cell);
  EXPECT_FALSE(r.moved_for_reachability);
  EXPECT_NEAR(r.target.x, 5.95, 1e-9);
  EXPECT_NEAR(r.target.y, 5.0, 1e-9);
  EXPECT_TRUE(cell.Contains(r.target));
  // A diagonal ray leaves through x = 6 at y = 5.5; the target stays on it, inside.
  const Point2 p = ClampToCell(cell, {5.0, 5.0}, {9.0, 7.0}, 0.05);
  EXPECT_TRUE(cell.Contains(p));
  EXPECT_LT(p.x, 6.0);
  EXPECT_NEAR(p.y - 5.0, 0.5 * (p.x - 5.0), 1e-9);
  EXPECT_NEAR(Distance(p, {6.0, 5.5}), 0.05, 1e-9);
  // A target inside is untouched.
  EXPECT_EQ(ClampToCell(cell, {5.0, 5.0}, {5.5, 4.5}, 0.05), (Point2{5.5, 4.5}));
}

TEST(ActionTransformTest, UnreachableTargetMovesBackAlongTheRayToAReachableCell) {
  // A wall at x = 7.0..7.1 m with inscribed cells either side splits the map; the free cells
  // beyond it are traversable but not connected to the robot.
  Costmap costmap = UniformCostmap();
  SetColumn(costmap, 69, Costmap::kInscribed);
  SetColumn(costmap, 70, Costmap::kLethal);
  SetColumn(costmap, 71, Costmap::kInscribed);
  const ActionResult r =
      TransformAction({0.0, 1.0}, {5.05, 5.05, 0.0}, nullptr, nullptr, costmap, ActionConfig{});
  EXPECT_TRUE(r.moved_for_reachability);
  EXPECT_TRUE(r.reachable);
  EXPECT_EQ(costmap.geometry().CellOf(r.target), (Cell{68, 50}));
  EXPECT_NEAR(r.target.y, 5.05, 1e-9);  // still on the ray
  EXPECT_NEAR(r.target.x, 6.85, 1e-9);  // the middle of the ray's chord through the cell
}

TEST(ActionTransformTest, UnknownTargetMovesBackToKnownFreeSpace) {
  Costmap costmap = UniformCostmap();
  for (int x = 80; x < 100; ++x) SetColumn(costmap, x, Costmap::kNoInformation);
  const ActionResult r =
      TransformAction({0.0, 1.0}, {5.05, 5.05, 0.0}, nullptr, nullptr, costmap, ActionConfig{});
  EXPECT_TRUE(r.moved_for_reachability);
  EXPECT_EQ(costmap.geometry().CellOf(r.target), (Cell{79, 50}));
}

TEST(ActionTransformTest, FallsBackToTheRobotsOwnCellWhenNothingIsReachable) {
  const Costmap costmap = UniformCostmap(Costmap::kLethal);
  const ActionResult r =
      TransformAction({0.5, 0.0}, {5.05, 5.05, 0.0}, nullptr, nullptr, costmap, ActionConfig{});
  EXPECT_TRUE(r.moved_for_reachability);
  EXPECT_EQ(costmap.geometry().CellOf(r.target), (Cell{50, 50}));
}

TEST(ActionTransformTest, TargetOutsideTheMapComesBackInside) {
  const Costmap costmap = UniformCostmap();
  const ActionResult r =
      TransformAction({0.0, 1.0}, {8.05, 5.05, 0.0}, nullptr, nullptr, costmap, ActionConfig{});
  EXPECT_TRUE(r.moved_for_reachability);
  EXPECT_EQ(costmap.geometry().CellOf(r.target), (Cell{99, 50}));
}

}  // namespace
}  // namespace vorex
