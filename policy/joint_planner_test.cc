#include "policy/joint_planner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "policy/exploration_snapshot.h"
#include "policy/strategy.h"
#include "policy/test_worlds.h"

namespace vorex {
namespace {

using testing::Robot;
using testing::TwoDoorRoom;

TEST(OptimisticModelTest, TakesUnknownAsFreeMarkedAndKeepsObstacles) {
  OccupancyGrid map = testing::UnknownGrid(4, 1);
  map.Set({1, 0}, kFree);
  map.Set({2, 0}, 64);  // free, below the obstacle threshold
  map.Set({3, 0}, OccupancyGrid::kObstacleThreshold);
  const OccupancyGrid model = OptimisticModel(map);
  EXPECT_EQ(model.At({0, 0}), kModelUnknown);
  EXPECT_TRUE(model.IsFree({0, 0}));
  EXPECT_EQ(model.At({1, 0}), kFree);
  EXPECT_EQ(model.At({2, 0}), kFree);
  EXPECT_EQ(model.At({3, 0}), kOccupied);
}

TEST(JointStrategyTest, SendsEachRobotToAKnownFreeTargetCell) {
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05), Robot(1, 1.05, 1.55)};
  JointStrategy joint;
  const auto decisions = joint.Decide(world.Context(robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 2u);
  for (const DecisionRecord& d : decisions) {
    ASSERT_TRUE(d.target) << d.robot;
    const Cell c = *world.map.geometry().CellOf(*d.target);
    EXPECT_TRUE(IsTargetCell(world.map, world.costmap, c)) << d.target->x << " " << d.target->y;
  }
}

TEST(JointStrategyTest, PlansTheRoundJointlySendingTheRobotsThroughDifferentDoors) {
  // Both robots stand in the middle of the room, as far from either door: what one robot sees
  // beyond a door the other would see again, so the joint round sends them apart.
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 3.05, 2.05), Robot(1, 3.05, 1.55)};
  JointStrategy joint;
  const auto decisions = joint.Decide(world.Context(robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 2u);
  ASSERT_TRUE(decisions[0].target && decisions[1].target);
  const double left = std::min(decisions[0].target->x, decisions[1].target->x);
  const double right = std::max(decisions[0].target->x, decisions[1].target->x);
  EXPECT_LT(left, 1.0);
  EXPECT_GT(right, 5.0);
}

TEST(JointStrategyTest, GivesNoTargetWhenNothingIsLeftToSee) {
  const auto world = TwoDoorRoom(0, 0);
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05)};
  JointStrategy joint;
  const auto decisions = joint.Decide(world.Context(robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_FALSE(decisions[0].target);
  EXPECT_EQ(decisions[0].no_target, NoTargetReason::kNoFrontier);
}

TEST(JointStrategyTest, AnExpiredDeadlineGivesOutOfTime) {
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05)};
  JointStrategy joint;
  const auto decisions =
      joint.Decide(world.Context(robots), Deadline::In(std::chrono::nanoseconds(0)));
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_FALSE(decisions[0].target);
  EXPECT_EQ(decisions[0].no_target, NoTargetReason::kOutOfTime);
}

TEST(JointStrategyTest, IsMadeByNameWithParametersAndNamesABadOne) {
  EXPECT_EQ(MakeStrategy("joint")->Name(), kJointStrategyName);
  EXPECT_EQ(MakeStrategy("joint:options=3:rounds=1")->Name(), kJointStrategyName);
  try {
    MakeStrategy("joint:bogus=1");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("joint"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakeStrategy("joint:options=0"), std::invalid_argument);
}

TEST(JointStrategyTest, SeesNoUnknownCellAtDepthZeroAndAsFarAsFreeWithoutALimit) {
  // Beyond the doors lies only unknown space: a model that sees no depth into it expects
  // nothing there, so nothing is worth a trip; without a limit both doors are.
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05)};
  JointStrategy blind(
      ParseJointPlannerParams("joint:depth=0", "joint", JointStrategy::DefaultParams()));
  const auto none = blind.Decide(world.Context(robots), Deadline::Never());
  ASSERT_EQ(none.size(), 1u);
  EXPECT_FALSE(none[0].target);
  EXPECT_EQ(none[0].no_target, NoTargetReason::kNoFrontier);
  JointStrategy deep(
      ParseJointPlannerParams("joint:depth=100", "joint", JointStrategy::DefaultParams()));
  JointStrategy unlimited;
  const auto a = deep.Decide(world.Context(robots), Deadline::Never());
  const auto b = unlimited.Decide(world.Context(robots), Deadline::Never());
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  ASSERT_TRUE(a[0].target && b[0].target);
  EXPECT_EQ(*a[0].target, *b[0].target);
}

TEST(JointStrategyTest, AFreePathDepthScalesWithTheKnownPartsFreePath) {
  // The room's walls are met in every direction from some of its cells, so every direction
  // has a finite free path of a few metres: scaled far up (1000 x) it sees as deep as no
  // limit; scaled to nothing (1e-6 x) it sees no unknown cell, as depth 0 does.
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05)};
  JointStrategy far(
      ParseJointPlannerParams("joint:free_path=1000", "joint", JointStrategy::DefaultParams()));
  JointStrategy unlimited;
  const auto a = far.Decide(world.Context(robots), Deadline::Never());
  const auto b = unlimited.Decide(world.Context(robots), Deadline::Never());
  ASSERT_TRUE(a[0].target && b[0].target);
  EXPECT_EQ(*a[0].target, *b[0].target);
  JointStrategy near(
      ParseJointPlannerParams("joint:free_path=0.000001", "joint", JointStrategy::DefaultParams()));
  EXPECT_FALSE(near.Decide(world.Context(robots), Deadline::Never())[0].target);
}

TEST(JointPlannerParamsTest, ReadTheModelsKeysAndRefuseNegativeValues) {
  const JointPlannerParams p =
      ParseJointPlannerParams("joint:depth=2.5:free_path=1.5:overhead=3", "joint");
  EXPECT_DOUBLE_EQ(p.unknown_depth, 2.5);
  EXPECT_DOUBLE_EQ(p.free_path_depth, 1.5);
  EXPECT_DOUBLE_EQ(p.goal_overhead_s, 3.0);
  EXPECT_THROW(ParseJointPlannerParams("joint:depth=-1", "joint"), std::invalid_argument);
  EXPECT_THROW(ParseJointPlannerParams("joint:free_path=-1", "joint"), std::invalid_argument);
  EXPECT_THROW(ParseJointPlannerParams("joint:overhead=-1", "joint"), std::invalid_argument);
}

TEST(JointPlannerParamsTest, StartFromTheGivenDefaults) {
  const JointPlannerParams p =
      ParseJointPlannerParams("joint:options=2", "joint", JointStrategy::DefaultParams());
  EXPECT_EQ(p.root_options, 2);
  EXPECT_EQ(p.rollout_rounds, 0);
  EXPECT_TRUE(p.known_targets_only);
  EXPECT_THROW(ParseJointPlannerParams("planner:options=2", "joint"), std::invalid_argument);
}

}  // namespace
}  // namespace vorex
