#include "client/path_follower.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace vorex {
namespace {

constexpr double kDt = 0.05;  // [s]
constexpr double kEps = 1e-9;

// Exact unicycle motion for one tick with the command held.
Pose2 Integrate(const Pose2& p, const VelocityCommand& cmd, double dt) {
  const double yaw_mid = p.yaw + 0.5 * cmd.angular * dt;
  return {p.x + cmd.linear * dt * std::cos(yaw_mid), p.y + cmd.linear * dt * std::sin(yaw_mid),
          NormalizeAngle(p.yaw + cmd.angular * dt)};
}

struct Trajectory {
  Pose2 final_pose;
  std::vector<VelocityCommand> commands;
  std::vector<Pose2> poses;  // before each command
};

// Drives a perfect unicycle along "path" from "start" until it has been at rest for a second
// or "max_time" [s] passed, checking the limits on every tick.
Trajectory Drive(const RobotSpec& spec, const std::vector<Point2>& path, Pose2 start,
                 double max_time = 60.0) {
  PathFollower follower(spec);
  follower.SetPath(path);
  Trajectory run;
  Pose2 pose = start;
  VelocityCommand prev;
  int at_rest = 0;
  for (double t = 0.0; t < max_time && at_rest < 20; t += kDt) {
    const VelocityCommand cmd = follower.ComputeCommand(pose, prev, kDt);
    EXPECT_LE(std::abs(cmd.linear), spec.max_linear_speed + kEps);
    EXPECT_LE(std::abs(cmd.angular), spec.max_angular_speed + kEps);
    EXPECT_LE(std::abs(cmd.linear - prev.linear) / kDt, spec.max_linear_accel + 1e-6);
    EXPECT_LE(std::abs(cmd.angular - prev.angular) / kDt, spec.max_angular_accel + 1e-6);
    EXPECT_GE(cmd.linear, 0.0);
    run.poses.push_back(pose);
    run.commands.push_back(cmd);
    pose = Integrate(pose, cmd, kDt);
    at_rest = (cmd.linear == 0.0 && cmd.angular == 0.0 && t > 1.0) ? at_rest + 1 : 0;
    prev = cmd;
  }
  run.final_pose = pose;
  return run;
}

TEST(PathFollowerTest, StraightPathReachesTheEndWithinLimits) {
  const RobotSpec spec;
  const Trajectory run = Drive(spec, {{0, 0}, {2, 0}, {6, 0}}, {0, 0, 0});
  EXPECT_NEAR(run.final_pose.x, 6.0, 0.05);
  EXPECT_NEAR(run.final_pose.y, 0.0, 0.01);
  double top = 0.0;
  for (const VelocityCommand& c : run.commands) top = std::max(top, c.linear);
  EXPECT_NEAR(top, spec.max_linear_speed, 1e-9);  // 6 m is long enough to reach full speed
  EXPECT_EQ(run.commands.back().linear, 0.0);
}

TEST(PathFollowerTest, NeverExceedsTheStoppingSpeed) {
  const RobotSpec spec;
  const Trajectory run = Drive(spec, {{0, 0}, {4, 0}}, {0, 0, 0});
  for (size_t i = 0; i < run.commands.size(); ++i) {
    const double d = std::max(0.0, 4.0 - run.poses[i].x);
    EXPECT_LE(run.commands[i].linear, std::sqrt(2.0 * spec.max_linear_accel * d) + kEps);
  }
}

TEST(PathFollowerTest, TurnsInPlaceForAPathBehindTheRobot) {
  const RobotSpec spec;
  const Trajectory run = Drive(spec, {{0, 0}, {-3, 0}}, {0, 0, 0});
  // The first second is a turn on the spot: no forward motion while the error is large.
  for (size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(run.commands[i].linear, 0.0) << "tick " << i;
  }
  EXPECT_GT(std::abs(run.commands[5].angular), 0.1);
  EXPECT_NEAR(run.final_pose.x, -3.0, 0.1);
  EXPECT_NEAR(run.final_pose.y, 0.0, 0.1);
}

TEST(PathFollowerTest, FollowsACornerAndStopsAtTheEnd) {
  const RobotSpec spec;
  std::vector<Point2> path;
  for (int i = 0; i <= 60; ++i) path.push_back({0.05 * i, 0.0});
  for (int i = 1; i <= 60; ++i) path.push_back({3.0, 0.05 * i});
  const Trajectory run = Drive(spec, path, {0, 0, 0});
  EXPECT_LT(Distance(run.final_pose.position(), {3.0, 3.0}), 0.1);
  // The angular ramp lets it swing wide of the corner by a few centimetres only.
  for (const Pose2& p : run.poses) {
    EXPECT_LT(p.x, 3.0 + 0.1);
    EXPECT_GT(p.y, -0.1);
  }
}

TEST(PathFollowerTest, DrivesAGridStaircaseAtNearlyFullSpeed) {
  // An 8-connected grid path at slope 1/3, as A* gives for a straight diagonal-ish line.
  const RobotSpec spec;
  std::vector<Point2> path = {{0, 0}};
  for (int i = 0; i < 60; ++i) {
    const Point2 last = path.back();
    path.push_back(i % 3 == 2 ? Point2{last.x + 0.05, last.y + 0.05}
                              : Point2{last.x + 0.05, last.y});
  }
  const Trajectory run = Drive(spec, path, {0, 0, std::atan2(1.0, 3.0)});
  double top = 0.0;
  for (const VelocityCommand& c : run.commands) top = std::max(top, c.linear);
  EXPECT_GT(top, 0.9);
  EXPECT_LT(Distance(run.final_pose.position(), path.back()), 0.05);
}

TEST(PathFollowerTest, BrakesToAHaltOnAnEmptyPath) {
  const RobotSpec spec;
  PathFollower follower(spec);
  follower.SetPath({});
  const VelocityCommand cmd = follower.ComputeCommand({0, 0, 0}, {0.5, 1.0}, 0.1);
  EXPECT_NEAR(cmd.linear, 0.5 - 0.03, 1e-12);
  EXPECT_NEAR(cmd.angular, 1.0 - 0.3, 1e-12);
}

TEST(PathFollowerTest, ProgressNeverMovesBackwards) {
  const RobotSpec spec;
  PathFollower follower(spec);
  follower.SetPath({{0, 0}, {2, 0}, {2, 0.2}, {0, 0.2}});  // a hairpin
  follower.ComputeCommand({1.9, 0.0, 0.0}, {}, kDt);
  const size_t seg = follower.progress_segment();
  // Close to the return leg, but that leg is beyond the window from the progress made.
  follower.ComputeCommand({1.0, 0.15, 0.0}, {}, kDt);
  EXPECT_GE(follower.progress_segment(), seg);
  EXPECT_LT(follower.RemainingLength(), 2.3);
}

TEST(PathFollowerTest, IsDeterministic) {
  const RobotSpec spec;
  const std::vector<Point2> path = {{0, 0}, {1, 1}, {2, 0}, {3, 1}};
  const Trajectory a = Drive(spec, path, {0, 0, 1.0});
  const Trajectory b = Drive(spec, path, {0, 0, 1.0});
  ASSERT_EQ(a.commands.size(), b.commands.size());
  for (size_t i = 0; i < a.commands.size(); ++i) {
    EXPECT_EQ(a.commands[i].linear, b.commands[i].linear);
    EXPECT_EQ(a.commands[i].angular, b.commands[i].angular);
  }
}

}  // namespace
}  // namespace vorex
