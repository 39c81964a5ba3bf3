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

// REP-117: -Inf ("too close to measure") and NaN ("invalid") say nothing about where free space
// ends, so they make neither their own beam nor a neighbour feasible.
TEST(ActionTransformTest, TooCloseAndInvalidReadingsAreNoDiscontinuity) {
  LaserScan scan = CircleScan(16, 2.0);
  scan.ranges[5] = -INFINITY;
  scan.ranges[11] = NAN;
  EXPECT_EQ(Feasible(scan), (std::vector<int>{}));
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

// A wall (lethal, inscribed either side) along column "x" from row "y0" to row "y1" inclusive.
void SetWall(Costmap& costmap, int x, int y0, int y1) {
  std::vector<uint8_t> data = costmap.data();
  const GridGeometry g = costmap.geometry();
  for (int y = y0; y <= y1; ++y) {
    data[g.IndexOf({x - 1, y})] = Costmap::kInscribed;
    data[g.IndexOf({x, y})] = Costmap::kLethal;
    data[g.IndexOf({x + 1, y})] = Costmap::kInscribed;
  }
  costmap = Costmap(g, std::move(data));
}

PlanOptions KnownOnly() {
  PlanOptions options;
  options.allow_unknown = false;
  return options;
}

TEST(ActionTransformTest, GeodesicClampPullsATargetBehindAWallInThePartnersCellBack) {
  // Robot 0 at (2, 5), robot 1 at (6, 5): the straight bisector is x = 4. A wall at x = 3 m
  // from y = 0 to 9 m leaves a door at the top, so robot 0 reaches (3.8, 5) only round it
  // (about 10 m) while robot 1 is 2.2 m away: that point is robot 1's.
  Costmap costmap = UniformCostmap();
  SetWall(costmap, 30, 0, 89);
  const std::vector<Point2> robots = {{2.05, 5.05}, {6.05, 5.05}};
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, KnownOnly());
  const GeodesicCell cell{&partition, 0};
  // 1.725 m straight ahead: (3.775, 5.05), beyond the wall, reachable through the door.
  const ActionResult r =
      TransformAction({0.0, -0.3}, {2.05, 5.05, 0.0}, nullptr, &cell, costmap, ActionConfig{});
  EXPECT_TRUE(r.clamped_to_cell);
  EXPECT_LT(r.target.x, 2.9);  // before the wall's inscribed cells
  EXPECT_GT(r.target.x, 2.05);
  EXPECT_NEAR(r.target.y, 5.05, 1e-9);
  EXPECT_EQ(partition.OwnerOf(*costmap.geometry().CellOf(r.target)), 0);
  // The same action without the clamp keeps the point beyond the wall: the door makes it
  // reachable, so only the geodesic cell rules it out.
  const ActionResult free =
      TransformAction({0.0, -0.3}, {2.05, 5.05, 0.0}, nullptr, nullptr, costmap, ActionConfig{});
  EXPECT_FALSE(free.moved_for_reachability);
  EXPECT_NEAR(free.target.x, 3.775, 1e-9);
}

TEST(ActionTransformTest, GeodesicClampKeepsATargetInTheRobotsCellBeyondTheStraightBisector) {
  // Robot 0 at (2, 5), robot 1 at (6, 5) behind a wall at x = 5 m without a door: (4.5, 5)
  // lies past the straight bisector x = 4 but only robot 0 reaches it.
  Costmap costmap = UniformCostmap();
  SetWall(costmap, 50, 0, 99);
  const std::vector<Point2> robots = {{2.05, 5.05}, {6.05, 5.05}};
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, KnownOnly());
  const GeodesicCell cell{&partition, 0};
  const double a1 = 2.0 * (2.45 - 0.5) / 3.5 - 1.0;  // 2.45 m: to (4.5, 5.05)
  const ActionResult r =
      TransformAction({0.0, a1}, {2.05, 5.05, 0.0}, nullptr, &cell, costmap, ActionConfig{});
  EXPECT_FALSE(r.clamped_to_cell);
  EXPECT_FALSE(r.moved_for_reachability);
  EXPECT_NEAR(r.target.x, 4.5, 1e-9);
  EXPECT_EQ(ClampToGeodesicCell(cell, {2.05, 5.05}, {4.6, 5.05}), (Point2{4.6, 5.05}));
}

TEST(ActionTransformTest, GeodesicClampStopsInTheLastOwnedCellOrAtTheRobot) {
  Costmap costmap = UniformCostmap();
  // Robots 0.3 m apart: of the cells between them robot 0 owns only x = 2.1..2.2 m.
  const std::vector<Point2> robots = {{2.05, 5.05}, {2.35, 5.05}};
  const GeodesicPartition partition = GeodesicVoronoi(costmap, robots, KnownOnly());
  const GeodesicCell cell{&partition, 0};
  EXPECT_NEAR(ClampToGeodesicCell(cell, {2.05, 5.05}, {5.0, 5.05}).x, 2.15, 1e-9);
  // Robots in neighbouring cells: robot 0 owns nothing on the ray but its own cell.
  const std::vector<Point2> touching = {{2.05, 5.05}, {2.15, 5.05}};
  const GeodesicPartition tight = GeodesicVoronoi(costmap, touching, KnownOnly());
  EXPECT_EQ(ClampToGeodesicCell(GeodesicCell{&tight, 0}, {2.05, 5.05}, {5.0, 5.05}),
            (Point2{2.05, 5.05}));
  EXPECT_EQ(ClampToGeodesicCell(GeodesicCell{}, {2.05, 5.05}, {5.0, 5.05}), (Point2{5.0, 5.05}));
  EXPECT_EQ(ClampToGeodesicCell(cell, {-1.0, 5.0}, {5.0, 5.05}), (Point2{-1.0, 5.0}));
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
