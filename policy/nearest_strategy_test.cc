#include "policy/nearest_strategy.h"

#include <gtest/gtest.h>

#include "policy/test_worlds.h"

namespace vorex {
namespace {

using testing::DistanceToFrontierCell;
using testing::OnTraversableFreeCell;
using testing::Robot;
using testing::TwoDoorRoom;

// The left doorway's frontier cells are at x = 0.35 m, the right one's at x = 5.75 m.
constexpr double kLeftFrontierX = 0.35;
constexpr double kRightFrontierX = 5.75;

TEST(NearestStrategyTest, SendsTheRobotToTheNearerFrontierOnAFreeCell) {
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05)};
  NearestStrategy strategy;
  strategy.Reset(1);
  const auto decisions = strategy.Decide(world.Context(robots));
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_EQ(decisions[0].robot, RobotId(0));
  ASSERT_TRUE(decisions[0].target.has_value());
  EXPECT_TRUE(OnTraversableFreeCell(world, *decisions[0].target));
  EXPECT_LT(DistanceToFrontierCell(world.map, *decisions[0].target), 0.3);
  EXPECT_LT(std::abs(decisions[0].target->x - kLeftFrontierX), 0.3);
}

TEST(NearestStrategyTest, PicksTheFarFrontierWhenTheRobotStandsNearIt) {
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 5.0, 2.05)};
  NearestStrategy strategy;
  const auto decisions = strategy.Decide(world.Context(robots));
  ASSERT_TRUE(decisions.at(0).target.has_value());
  EXPECT_LT(std::abs(decisions[0].target->x - kRightFrontierX), 0.3);
}

TEST(NearestStrategyTest, GivesTwoRobotsDifferentFrontiers) {
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05), Robot(1, 1.05, 1.05)};
  NearestStrategy strategy;
  const auto decisions = strategy.Decide(world.Context(robots));
  ASSERT_EQ(decisions.size(), 2u);
  ASSERT_TRUE(decisions[0].target && decisions[1].target);
  EXPECT_LT(std::abs(decisions[0].target->x - kLeftFrontierX), 0.3);
  EXPECT_LT(std::abs(decisions[1].target->x - kRightFrontierX), 0.3);
}

TEST(NearestStrategyTest, AvoidsTheFrontierAnotherRobotIsDrivingTo) {
  const auto world = TwoDoorRoom();
  RobotView busy = Robot(0, 3.0, 2.05, /*needs_goal=*/false);
  busy.goal = Point2{0.45, 2.05};
  const std::vector<RobotView> robots = {busy, Robot(1, 1.05, 2.05)};
  NearestStrategy strategy;
  const auto decisions = strategy.Decide(world.Context(robots));
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_EQ(decisions[0].robot, RobotId(1));
  ASSERT_TRUE(decisions[0].target.has_value());
  EXPECT_LT(std::abs(decisions[0].target->x - kRightFrontierX), 0.3);
}

TEST(NearestStrategyTest, SharesTheOnlyFrontierRatherThanIdling) {
  const auto world = TwoDoorRoom(5, 0);
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05), Robot(1, 2.05, 2.05)};
  NearestStrategy strategy;
  const auto decisions = strategy.Decide(world.Context(robots));
  ASSERT_TRUE(decisions.at(0).target && decisions.at(1).target);
  EXPECT_EQ(*decisions[0].target, *decisions[1].target);
}

TEST(NearestStrategyTest, ReturnsNoTargetWhenNoFrontierIsLeft) {
  const auto world = TwoDoorRoom(0, 0);
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05), Robot(1, 3.05, 2.05)};
  NearestStrategy strategy;
  const auto decisions = strategy.Decide(world.Context(robots));
  ASSERT_EQ(decisions.size(), 2u);
  EXPECT_FALSE(decisions[0].target.has_value());
  EXPECT_FALSE(decisions[1].target.has_value());
}

TEST(NearestStrategyTest, ReturnsNoTargetWhenTheOnlyFrontierIsWalledOff) {
  auto map = testing::UnknownGrid(60, 40);
  testing::AddRoom(map, 5, 5, 55, 35);
  testing::FillCells(map, 4, 18, 4, 22, kFree);       // left doorway
  testing::FillCells(map, 30, 5, 30, 35, kOccupied);  // wall splitting the room
  const auto world = testing::MakeWorld(std::move(map));
  const std::vector<RobotView> robots = {Robot(0, 4.05, 2.05)};
  NearestStrategy strategy;
  const auto decisions = strategy.Decide(world.Context(robots));
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_FALSE(decisions[0].target.has_value());
}

TEST(NearestStrategyTest, DecidesOnlyForRobotsThatAsk) {
  const auto world = TwoDoorRoom();
  const std::vector<RobotView> robots = {Robot(0, 1.05, 2.05, false), Robot(1, 3.05, 2.05, false)};
  NearestStrategy strategy;
  EXPECT_TRUE(strategy.Decide(world.Context(robots)).empty());
}

}  // namespace
}  // namespace vorex
