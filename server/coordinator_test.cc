#include "server/coordinator.h"

#include <gtest/gtest.h>

#include <numbers>
#include <stdexcept>

namespace vorex {
namespace {

// A 10 m x 6 m map frame at 0.1 m.
CoordinatorConfig Config(const std::string& strategy = "nearest") {
  CoordinatorConfig config;
  config.map_geometry = GridGeometry(0.1, {0.0, 0.0}, {100, 60});
  config.strategy = strategy;
  config.seed = 1;
  return config;
}

// A scan from inside a 4 m x 4 m room whose right wall has a 1 m opening: every beam hits a
// wall at its true distance except those through the opening, which read max range.
LaserScan RoomScan(const Pose2& pose) {
  LaserScan scan;
  scan.angle_min = -std::numbers::pi;
  scan.angle_increment = 2.0 * std::numbers::pi / 720;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  for (int i = 0; i < 720; ++i) {
    const double a = pose.yaw + scan.AngleOf(i);
    const double c = std::cos(a), s = std::sin(a);
    double r = 5.0;
    // Walls x = 0.5, x = 4.5, y = 0.5, y = 4.5 (the opening: x = 4.5, 2.0 < y < 3.0).
    auto hit = [&](double t) {
      if (t > 0 && t < r) r = t;
    };
    if (c < 0) hit((0.5 - pose.x) / c);
    if (s < 0) hit((0.5 - pose.y) / s);
    if (s > 0) hit((4.5 - pose.y) / s);
    if (c > 0) {
      const double t = (4.5 - pose.x) / c;
      const double y = pose.y + t * s;
      if (!(y > 2.0 && y < 3.0)) hit(t);
    }
    scan.ranges.push_back(static_cast<float>(std::min(r, 5.0)));
  }
  return scan;
}

TEST(CoordinatorTest, RejectsAnUnknownStrategyByName) {
  EXPECT_THROW(Coordinator(Config("magic")), std::invalid_argument);
}

TEST(CoordinatorTest, AssignsIdsInOrderOfArrival) {
  Coordinator c(Config());
  EXPECT_EQ(c.Register({"a", {}, {1.0, 1.0, 0.0}}), 0);
  EXPECT_EQ(c.Register({"b", {}, {2.0, 1.0, 0.0}}), 1);
}

TEST(CoordinatorTest, SendsTheRobotTowardsTheOpeningItsScanRevealed) {
  Coordinator c(Config());
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto replies = c.RequestGoals(ids, 0.5);
  ASSERT_EQ(replies.size(), 1u);
  ASSERT_TRUE(replies[0].target.has_value());
  EXPECT_EQ(replies[0].step, 1);
  // The only frontiers are beyond the opening in the right wall.
  EXPECT_GT(replies[0].target->x, 3.5);
  EXPECT_EQ(c.step(), 1);
  ASSERT_EQ(c.decisions().size(), 1u);
  EXPECT_EQ(c.decisions()[0].outcome, GoalStatus::kActive);
  c.ReportOutcome(id, GoalStatus::kReached, 5.0);
  EXPECT_EQ(c.decisions()[0].outcome, GoalStatus::kReached);
}

TEST(CoordinatorTest, NeverSendsARobotBackToATargetThatFailed) {
  Coordinator c(Config());
  const Pose2 pose{2.5, 2.5, 0.0};
  const RobotId id = c.Register({"robot0", {}, pose});
  c.Observe(id, 0.0, pose, RoomScan(pose));
  const std::vector<RobotId> ids = {id};
  const auto first = c.RequestGoals(ids, 0.5);
  ASSERT_TRUE(first[0].target.has_value());
  c.ReportOutcome(id, GoalStatus::kUnreachable, 1.0);
  const auto second = c.RequestGoals(ids, 1.5);
  if (second[0].target) {
    EXPECT_GT(Distance(*second[0].target, *first[0].target), 0.5);
  }
  EXPECT_EQ(c.decisions().size(), 2u);
}

TEST(CoordinatorTest, AnUnknownRobotIdIsAnError) {
  Coordinator c(Config());
  const std::vector<RobotId> ids = {7};
  EXPECT_THROW(c.RequestGoals(ids, 0.0), std::out_of_range);
  EXPECT_THROW(c.ReportOutcome(7, GoalStatus::kReached, 0.0), std::out_of_range);
}

TEST(CoordinatorTest, ARobotThatLeftIsNoLongerConsidered) {
  Coordinator c(Config());
  const Pose2 a{2.5, 2.5, 0.0}, b{2.0, 1.5, 0.0};
  const RobotId ra = c.Register({"a", {}, a});
  const RobotId rb = c.Register({"b", {}, b});
  c.Observe(ra, 0.0, a, RoomScan(a));
  c.Observe(rb, 0.0, b, RoomScan(b));
  c.Leave(rb);
  const std::vector<RobotId> ids = {ra};
  const auto replies = c.RequestGoals(ids, 1.0);
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_TRUE(replies[0].target.has_value());
}

}  // namespace
}  // namespace vorex
