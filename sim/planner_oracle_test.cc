#include "sim/planner_oracle.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "core/costmap.h"
#include "core/occupancy_grid.h"
#include "sim/oracle_strategy.h"
#include "sim/truth_strategies.h"
#include "sim/truth_test_worlds.h"
#include "sim/wall_peek.h"

namespace vorex {
namespace {

using namespace truth_test;  // the shared fixtures

DecisionContext ContextOf(const Known& known, const std::vector<RobotView>& robots) {
  return {known.map, known.costmap, robots, 1, 0.0};
}

TEST(PlannerOracleTest, GoesWhereTheTruthHasSomethingToSee) {
  // Both doorways look alike in the merged map; only the right one leads somewhere.
  const World world = ThreeRooms(/*left_room=*/false);
  const Known known = MiddleRoomKnown(world);
  const std::vector<RobotView> robots = {Asking(0, {4.6, 2.0})};  // a little nearer the left
  PlannerOracleStrategy planner(world);
  const auto decisions = planner.Decide(ContextOf(known, robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_EQ(decisions[0].robot, RobotId(0));
  ASSERT_TRUE(decisions[0].target);
  EXPECT_GT(decisions[0].target->x, 5.5);
  ExpectTrulyTraversable(world, *decisions[0].target);
  // Reachable by the robot's planner: known free, or unknown next to known free space.
  const Cell c = *world.geometry().CellOf(*decisions[0].target);
  EXPECT_TRUE(known.map.IsFree(c) || known.map.IsFree({c.x - 1, c.y}));
}

TEST(PlannerOracleTest, PlansTheRoundJointlyAndSplitsTheRobots) {
  const World world = ThreeRooms(/*left_room=*/true);
  const Known known = MiddleRoomKnown(world);
  // Both nearer the left room: one of them goes left, the other right.
  const std::vector<RobotView> robots = {Asking(0, {4.0, 2.0}), Asking(1, {4.5, 2.0})};
  PlannerOracleStrategy planner(world);
  const auto decisions = planner.Decide(ContextOf(known, robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 2u);
  ASSERT_TRUE(decisions[0].target);
  ASSERT_TRUE(decisions[1].target);
  EXPECT_NE(decisions[0].target->x < 5.0, decisions[1].target->x < 5.0)
      << decisions[0].target->x << "," << decisions[0].target->y << " " << decisions[1].target->x
      << "," << decisions[1].target->y;
  ExpectTrulyTraversable(world, *decisions[0].target);
  ExpectTrulyTraversable(world, *decisions[1].target);
  // Every combination of the two robots' options was simulated, not one robot after the other.
  EXPECT_EQ(planner.decisions(), 1);
  EXPECT_GT(planner.assignments_simulated(), 2);
}

TEST(PlannerOracleTest, ARobotDrivingThereCountsAsHavingThatAreaCovered) {
  const World world = ThreeRooms(/*left_room=*/true);
  const Known known = MiddleRoomKnown(world);
  std::vector<RobotView> robots = {Asking(0, {4.0, 2.0}), Asking(1, {4.5, 2.0})};
  robots[0].needs_goal = false;
  robots[0].goal = Point2{2.5, 2.0};  // into the left room
  PlannerOracleStrategy planner(world);
  const auto decisions = planner.Decide(ContextOf(known, robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_EQ(decisions[0].robot, RobotId(1));
  ASSERT_TRUE(decisions[0].target);
  EXPECT_GT(decisions[0].target->x, 5.0);
}

TEST(PlannerOracleTest, IsDeterministicAndResetKeepsItSo) {
  const World world = ThreeRooms(/*left_room=*/true);
  const Known known = MiddleRoomKnown(world);
  const std::vector<RobotView> robots = {Asking(0, {5.0, 2.0}), Asking(1, {5.0, 1.0})};
  PlannerOracleStrategy a(world), b(world);
  const auto first = a.Decide(ContextOf(known, robots), Deadline::Never());
  a.Reset(7);
  const auto again = a.Decide(ContextOf(known, robots), Deadline::Never());
  const auto other = b.Decide(ContextOf(known, robots), Deadline::Never());
  ASSERT_EQ(first.size(), 2u);
  for (size_t i = 0; i < first.size(); ++i) {
    ASSERT_TRUE(first[i].target);
    EXPECT_EQ(first[i].target, again[i].target);
    EXPECT_EQ(first[i].target, other[i].target);
  }
}

TEST(PlannerOracleTest, GivesNoTargetWhenEverythingIsKnown) {
  const World world = ThreeRooms(/*left_room=*/true);
  Known known{world.truth(), {}};
  known.costmap = InflateObstacles(known.map, InflationParams{});
  const std::vector<RobotView> robots = {Asking(0, {5.0, 2.0}), Asking(1, {4.0, 1.0})};
  PlannerOracleStrategy planner(world);
  const auto decisions = planner.Decide(ContextOf(known, robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 2u);
  EXPECT_FALSE(decisions[0].target);
  EXPECT_FALSE(decisions[1].target);
}

TEST(PlannerOracleTest, ThreeAskingRobotsAreDecidedOneAtATime) {
  const World world = ThreeRooms(/*left_room=*/true);
  const Known known = MiddleRoomKnown(world);
  const std::vector<RobotView> robots = {Asking(0, {4.0, 2.0}), Asking(1, {5.0, 2.0}),
                                         Asking(2, {6.0, 2.0})};
  PlannerOracleStrategy planner(world);
  const auto decisions = planner.Decide(ContextOf(known, robots), Deadline::Never());
  ASSERT_EQ(decisions.size(), 3u);
  for (const DecisionRecord& d : decisions) {
    ASSERT_TRUE(d.target);
    ExpectTrulyTraversable(world, *d.target);
  }
  EXPECT_NE(decisions[0].target, decisions[1].target);
  EXPECT_NE(decisions[1].target, decisions[2].target);
  EXPECT_NE(decisions[0].target, decisions[2].target);
}

TEST(PlannerOracleTest, ParsesItsParametersAndNamesABadOne) {
  const PlannerOracleParams p = ParsePlannerOracleParams("planner:options=3:rounds=0:target=0.8");
  EXPECT_EQ(p.root_options, 3);
  EXPECT_EQ(p.rollout_rounds, 0);
  EXPECT_DOUBLE_EQ(p.target_coverage, 0.8);
  EXPECT_EQ(ParsePlannerOracleParams("planner").root_options, PlannerOracleParams{}.root_options);
  for (const char* bad : {"planner:bogus=2", "planner:rounds=x", "planner:options=0",
                          "planner:rounds", "planner:target=1.5", "oracle"}) {
    EXPECT_THROW(ParsePlannerOracleParams(bad), std::invalid_argument) << bad;
  }
  try {
    ParsePlannerOracleParams("planner:bogus=2");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos) << e.what();
  }
}

TEST(PlannerOracleTest, TheGroundTruthStrategiesAreKnownByName) {
  EXPECT_TRUE(IsGroundTruthStrategy("oracle"));
  EXPECT_TRUE(IsGroundTruthStrategy("planner"));
  EXPECT_TRUE(IsGroundTruthStrategy("planner:rounds=1"));
  EXPECT_FALSE(IsGroundTruthStrategy("utility"));
  EXPECT_FALSE(IsGroundTruthStrategy("plan"));
  const World world = ThreeRooms(/*left_room=*/true);
  EXPECT_EQ(MakeGroundTruthStrategy("oracle", world)->Name(), kOracleStrategyName);
  EXPECT_EQ(MakeGroundTruthStrategy("planner:options=2", world)->Name(),
            kPlannerOracleStrategyName);
  EXPECT_THROW(MakeGroundTruthStrategy("oracle:x=1", world), std::invalid_argument);
  EXPECT_THROW(MakeGroundTruthStrategy("planner:x=1", world), std::invalid_argument);
  EXPECT_TRUE(IsGroundTruthStrategy("peek:band=2"));
  EXPECT_EQ(MakeGroundTruthStrategy("peek", world)->Name(), kWallPeekStrategyName);
  EXPECT_THROW(MakeGroundTruthStrategy("peek:band=0", world), std::invalid_argument);
}

TEST(WallPeekTest, ParsesItsBandAndJointsKeys) {
  const WallPeekParams p = ParseWallPeekParams("peek:band=2.5:options=3");
  EXPECT_DOUBLE_EQ(p.band_m, 2.5);
  EXPECT_EQ(p.joint.root_options, 3);
  EXPECT_EQ(p.joint.rollout_rounds, 0);  // joint's defaults, not the planner's
  EXPECT_DOUBLE_EQ(ParseWallPeekParams("peek").band_m, 1.0);
  for (const char* bad :
       {"peek:band=", "peek:band=-1", "peek:band=2x", "peek:bogus=1", "peek:walls=0.5"}) {
    EXPECT_THROW(ParseWallPeekParams(bad), std::invalid_argument) << bad;
  }
}

TEST(WallPeekTest, TheModelHasTheTruthsWallsWithinTheBandOnly) {
  const GridGeometry g(0.1, {0.0, 0.0}, {10, 1});
  OccupancyGrid map(g, kUnknown), truth(g, kOccupied);
  map.Set({0, 0}, kFree);
  truth.Set({0, 0}, kFree);
  truth.Set({1, 0}, kFree);
  const OccupancyGrid model = WallPeekModel(map, truth, 0.3);
  EXPECT_EQ(model.At({0, 0}), kFree);
  EXPECT_EQ(model.At({1, 0}), kModelUnknown);  // truly free: stays unknown
  EXPECT_EQ(model.At({2, 0}), kOccupied);
  EXPECT_EQ(model.At({3, 0}), kOccupied);
  EXPECT_EQ(model.At({4, 0}), kModelUnknown);  // beyond 0.3 m
}

}  // namespace
}  // namespace vorex
