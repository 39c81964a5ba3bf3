#include "sim/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace vorex {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDt = 0.05;  // [s]

// A 20 m x 20 m room at 0.1 m with 0.2 m walls: free space is [0.2, 19.8]^2.
World Room() {
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {200, 200}), kFree);
  for (int y = 0; y < 200; ++y) {
    for (int x = 0; x < 200; ++x) {
      if (x < 2 || y < 2 || x >= 198 || y >= 198) map.Set({x, y}, kOccupied);
    }
  }
  return World("room", map);
}

TEST(KinematicsTest, FromRestTheRobotReachesTopSpeedOnlyAfterThreePointThreeSeconds) {
  const World w = Room();
  DiffDriveBody body(RobotSpec{}, {1.0, 10.0, 0.0});
  double t = 0.0;
  while (body.linear_velocity() < 1.0 - 1e-12) {
    body.Step({5.0, 0.0}, kDt, w, {});
    t += kDt;
    EXPECT_NEAR(body.linear_velocity(), std::min(0.3 * t, 1.0), 1e-9);
    ASSERT_LT(t, 10.0);
  }
  EXPECT_NEAR(t, 1.0 / 0.3, kDt);
  for (int i = 0; i < 20; ++i) {
    body.Step({5.0, 0.0}, kDt, w, {});
    EXPECT_EQ(body.linear_velocity(), 1.0);
  }
  // Braking obeys the same limit.
  body.Step({0.0, 0.0}, kDt, w, {});
  EXPECT_NEAR(body.linear_velocity(), 1.0 - 0.3 * kDt, 1e-12);
}

TEST(KinematicsTest, TurnRateIsClampedAndAccelerationLimited) {
  const World w = Room();
  const RobotSpec spec;
  DiffDriveBody body(spec, {10.0, 10.0, 0.0});
  body.Step({0.0, 100.0}, kDt, w, {});
  EXPECT_NEAR(body.angular_velocity(), spec.max_angular_accel * kDt, 1e-12);
  for (int i = 0; i < 40; ++i) body.Step({0.0, 100.0}, kDt, w, {});
  EXPECT_EQ(body.angular_velocity(), spec.max_angular_speed);
  body.Step({0.0, -100.0}, kDt, w, {});
  EXPECT_NEAR(body.angular_velocity(), spec.max_angular_speed - spec.max_angular_accel * kDt,
              1e-12);
  // Turning in place does not move the disc or the odometer.
  EXPECT_NEAR(body.pose().x, 10.0, 1e-12);
  EXPECT_NEAR(body.pose().y, 10.0, 1e-12);
  EXPECT_EQ(body.odometer(), 0.0);
}

TEST(KinematicsTest, IntegrateArcIsTheExactUnicycleArc) {
  const Pose2 start{1.0, 2.0, 0.3};
  // A straight line.
  const Pose2 line = IntegrateArc(start, 0.5, 0.0, 2.0);
  EXPECT_NEAR(line.x, 1.0 + std::cos(0.3), 1e-12);
  EXPECT_NEAR(line.y, 2.0 + std::sin(0.3), 1e-12);
  EXPECT_NEAR(line.yaw, 0.3, 1e-12);
  // A quarter circle of radius 2 to the left.
  const Pose2 quarter = IntegrateArc({0.0, 0.0, 0.0}, 1.0, 0.5, kPi);
  EXPECT_NEAR(quarter.x, 2.0, 1e-12);
  EXPECT_NEAR(quarter.y, 2.0, 1e-12);
  EXPECT_NEAR(quarter.yaw, kPi / 2, 1e-12);
  // A full circle comes back.
  const Pose2 full = IntegrateArc(start, 0.7, 1.0, 2 * kPi);
  EXPECT_NEAR(full.x, start.x, 1e-12);
  EXPECT_NEAR(full.y, start.y, 1e-12);
  // Tiny turn rates converge to the straight line.
  const Pose2 almost = IntegrateArc(start, 0.5, 1e-9, 2.0);
  EXPECT_NEAR(almost.x, line.x, 1e-9);
  EXPECT_NEAR(almost.y, line.y, 1e-9);
}

TEST(KinematicsTest, ConstantCommandsFollowTheArcExactly) {
  const World w = Room();
  DiffDriveBody body(RobotSpec{}, {10.0, 8.0, 0.0});
  // Reach the commanded velocities first.
  for (int i = 0; i < 100; ++i) body.Step({0.5, 0.4}, kDt, w, {});
  ASSERT_EQ(body.linear_velocity(), 0.5);
  ASSERT_EQ(body.angular_velocity(), 0.4);
  const Pose2 start = body.pose();
  const double odometer = body.odometer();
  for (int i = 0; i < 200; ++i) {
    const StepResult r = body.Step({0.5, 0.4}, kDt, w, {});
    EXPECT_FALSE(r.collided);
    EXPECT_NEAR(r.distance, 0.5 * kDt, 1e-12);
  }
  const Pose2 expected = IntegrateArc(start, 0.5, 0.4, 200 * kDt);
  EXPECT_NEAR(body.pose().x, expected.x, 1e-9);
  EXPECT_NEAR(body.pose().y, expected.y, 1e-9);
  EXPECT_NEAR(NormalizeAngle(body.pose().yaw - expected.yaw), 0.0, 1e-9);
  // Every pose stays on the circle of radius v / w about the same centre.
  const Point2 centre{start.x - 1.25 * std::sin(start.yaw), start.y + 1.25 * std::cos(start.yaw)};
  EXPECT_NEAR(Distance(body.pose().position(), centre), 1.25, 1e-9);
  EXPECT_NEAR(body.odometer() - odometer, 0.5 * 200 * kDt, 1e-9);
}

TEST(KinematicsTest, DrivingIntoAWallAtFullSpeedNeverEntersIt) {
  const World w = Room();
  const RobotSpec spec;
  DiffDriveBody body(spec, {15.0, 10.0, 0.0});
  bool collided = false;
  for (int i = 0; i < 200; ++i) {  // 10 s
    const StepResult r = body.Step({1.0, 0.0}, kDt, w, {});
    collided |= r.collided;
    ASSERT_GE(w.ClearanceAt(body.pose().position()), spec.radius) << i;
    ASSERT_TRUE(w.IsFreeDisc(body.pose().position(), spec.radius));
  }
  EXPECT_TRUE(collided);
  EXPECT_EQ(body.linear_velocity(), 0.0);
  // It ends touching the east wall at x = 19.8.
  EXPECT_NEAR(body.pose().x, 19.8 - spec.radius, 1e-3);
  EXPECT_NEAR(body.odometer(), body.pose().x - 15.0, 1e-9);
  // Turning in place at the wall is allowed.
  const StepResult turn = body.Step({0.0, 1.0}, kDt, w, {});
  EXPECT_FALSE(turn.collided);
  EXPECT_GT(body.pose().yaw, 0.0);
}

TEST(KinematicsTest, ALongStepDoesNotTunnelThroughAThinWall) {
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {100, 20}), kFree);
  for (int y = 0; y < 20; ++y) map.Set({50, y}, kOccupied);  // a 0.1 m wall at x = 5.0
  const World w("thin", map);
  DiffDriveBody body(RobotSpec{}, {3.0, 1.0, 0.0});
  const StepResult r = body.Step({1.0, 0.0}, 10.0, w, {});  // v = 1 m/s for 10 s
  EXPECT_TRUE(r.collided);
  EXPECT_LT(body.pose().x, 5.0 - 0.105 + 1e-9);
  EXPECT_NEAR(body.pose().x, 5.0 - 0.105, 1e-3);
  EXPECT_NEAR(r.distance, body.pose().x - 3.0, 1e-12);
}

TEST(KinematicsTest, NeverOverlapsAnotherRobot) {
  const World w = Room();
  const RobotSpec spec;
  DiffDriveBody body(spec, {5.0, 10.0, 0.0});
  const std::vector<Disc> others = {{{7.0, 10.05}, 0.105}};
  bool collided = false;
  for (int i = 0; i < 200; ++i) {
    collided |= body.Step({1.0, 0.0}, kDt, w, others).collided;
    ASSERT_GE(Distance(body.pose().position(), others[0].centre), 2 * spec.radius);
  }
  EXPECT_TRUE(collided);
  EXPECT_NEAR(Distance(body.pose().position(), others[0].centre), 2 * spec.radius, 1e-3);
}

TEST(KinematicsTest, RandomDrivingInTheOfficeStaysCollisionFree) {
  const World w = MakeWorld("office");
  const RobotSpec spec;
  const std::vector<Pose2> starts = w.SampleStarts(2, spec.radius, 4);
  DiffDriveBody body(spec, starts[0]);
  const std::vector<Disc> others = {{starts[1].position(), spec.radius}};
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> v(-0.5, 1.0), omega(-2.0, 2.0);
  int collisions = 0;
  double travelled = 0.0;
  VelocityCommand cmd;
  for (int i = 0; i < 4000; ++i) {
    if (i % 20 == 0) cmd = {v(rng), omega(rng)};
    const StepResult r = body.Step(cmd, kDt, w, others);
    collisions += r.collided;
    travelled += r.distance;
    ASSERT_TRUE(w.IsFreeDisc(body.pose().position(), spec.radius)) << i;
    ASSERT_GE(Distance(body.pose().position(), others[0].centre), 2 * spec.radius);
  }
  EXPECT_GT(collisions, 0);
  EXPECT_NEAR(body.odometer(), travelled, 1e-9);
  EXPECT_GT(travelled, 10.0);
}

TEST(KinematicsTest, ReversingMovesBackwards) {
  const World w = Room();
  DiffDriveBody body(RobotSpec{}, {10.0, 10.0, 0.0});
  for (int i = 0; i < 20; ++i) body.Step({-1.0, 0.0}, kDt, w, {});
  EXPECT_LT(body.pose().x, 10.0);
  EXPECT_LT(body.linear_velocity(), 0.0);
  EXPECT_NEAR(body.odometer(), 10.0 - body.pose().x, 1e-12);
}

TEST(KinematicsTest, ABodyStartingInCollisionMayOnlyBackOut) {
  const World w = Room();
  DiffDriveBody body(RobotSpec{}, {19.75, 10.0, 0.0});  // overlapping the east wall
  EXPECT_TRUE(body.Step({1.0, 0.0}, kDt, w, {}).collided);
  EXPECT_EQ(body.pose().x, 19.75);
  body.Teleport({19.75, 10.0, kPi - 1e-9});
  for (int i = 0; i < 10; ++i) body.Step({1.0, 0.0}, kDt, w, {});
  EXPECT_LT(body.pose().x, 19.75);
}

TEST(KinematicsTest, ZeroTimeStepChangesNothing) {
  const World w = Room();
  DiffDriveBody body(RobotSpec{}, {10.0, 10.0, 0.0});
  const StepResult r = body.Step({1.0, 1.0}, 0.0, w, {});
  EXPECT_FALSE(r.collided);
  EXPECT_EQ(r.distance, 0.0);
  EXPECT_EQ(body.pose(), (Pose2{10.0, 10.0, 0.0}));
  EXPECT_EQ(body.linear_velocity(), 0.0);
}

}  // namespace
}  // namespace vorex
