#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <iostream>
#include <stdexcept>
#include <string>

#include "policy/strategy.h"
#include "policy/test_worlds.h"

namespace vorex {
namespace {

TEST(StrategyFactoryTest, ListsTheSixClassicalStrategiesInOrder) {
  EXPECT_EQ(StrategyNames(),
            (std::vector<std::string>{"nearest", "cost", "utility", "rrt", "voronoi", "joint"}));
}

TEST(StrategyFactoryTest, MakesEveryListedStrategyUnderItsName) {
  for (const std::string& name : StrategyNames()) {
    const auto strategy = MakeStrategy(name);
    ASSERT_NE(strategy, nullptr) << name;
    EXPECT_EQ(strategy->Name(), name);
  }
}

TEST(StrategyFactoryTest, TakesUtilityAndVoronoiWeightsAfterTheName) {
  EXPECT_EQ(MakeStrategy("utility:w_gain=0.6:w_distance=0.2:w_overlap=0")->Name(), "utility");
  EXPECT_EQ(MakeStrategy("voronoi:w_distance=2")->Name(), "voronoi");
  EXPECT_THROW(MakeStrategy("utility:w_speed=1"), std::invalid_argument);
  EXPECT_THROW(MakeStrategy("utility:w_gain=abc"), std::invalid_argument);
  EXPECT_THROW(MakeStrategy("voronoi:w_overlap=1"), std::invalid_argument);
  EXPECT_THROW(MakeStrategy("nearest:w_gain=1"), std::invalid_argument);
}

TEST(StrategyFactoryTest, ThrowsNamingTheUnknownStrategyAndTheKnownOnes) {
  try {
    MakeStrategy("teleport");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("teleport"));
    for (const std::string& name : StrategyNames()) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(name));
    }
  }
}

// A 20 m x 20 m map at 0.05 m (400 x 400 cells): the left half known, cut into rooms by walls
// with doorways, the right half unknown; three robots ask at once.
class DecideOnLargeMapTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DecideOnLargeMapTest, DecidesForThreeRobotsOnA400By400Map) {
  auto map = testing::UnknownGrid(400, 400, 0.05);
  testing::FillCells(map, 0, 0, 199, 399, kFree);
  testing::FillCells(map, 0, 0, 199, 0, kOccupied);
  testing::FillCells(map, 0, 399, 199, 399, kOccupied);
  testing::FillCells(map, 0, 0, 0, 399, kOccupied);
  for (int y : {100, 200, 300}) {
    testing::FillCells(map, 0, y, 199, y + 1, kOccupied);
    testing::FillCells(map, 40, y, 60, y + 1, kFree);
    testing::FillCells(map, 140, y, 160, y + 1, kFree);
  }
  testing::FillCells(map, 100, 0, 101, 399, kOccupied);
  for (int y : {50, 150, 250, 350}) testing::FillCells(map, 100, y - 10, 101, y + 10, kFree);
  const auto world = testing::MakeWorld(std::move(map));
  const std::vector<RobotView> robots = {testing::Robot(0, 2.5, 2.5), testing::Robot(1, 7.5, 12.5),
                                         testing::Robot(2, 2.5, 17.5)};
  const auto strategy = MakeStrategy(GetParam());
  strategy->Reset(9);
  for (int step = 1; step <= 3; ++step) {
    const auto decisions = strategy->Decide(world.Context(robots, step), Deadline::Never());
    ASSERT_EQ(decisions.size(), 3u);
    for (const DecisionRecord& d : decisions) {
      ASSERT_TRUE(d.target.has_value()) << "robot " << d.robot;
      EXPECT_TRUE(testing::OnTraversableFreeCell(world, *d.target)) << "robot " << d.robot;
    }
  }
}

// A maze corridor under a three-cell-thick wall that the robot's scans saw only faintly: its
// near and middle rows hold in-between values (cells hit as often as passed, p(occupied) 0.55:
// OccupancyGrid::IsFree counts them free, a saved map shows them unknown), its far row and
// everything behind it were never seen. The long frontier on the wall's far side is the
// nearest and largest; a doorway at the corridor's right end leads to unknown space too.
testing::TestWorld ThickWallMaze() {
  auto map = testing::UnknownGrid(40, 30);
  testing::FillCells(map, 1, 1, 38, 9, kOccupied);
  testing::FillCells(map, 2, 2, 37, 9, kFree);   // the corridor, y 0.2 .. 1.0 m
  testing::FillCells(map, 1, 10, 38, 11, 55);    // the wall's near and middle rows
  testing::FillCells(map, 38, 4, 38, 7, kFree);  // the doorway to x = 39 (unknown)
  return testing::MakeWorld(std::move(map));
}

class DecideInThickWallMazeTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DecideInThickWallMazeTest, SendsRobotsOnlyToKnownFreeReachableCells) {
  const auto world = ThickWallMaze();
  std::vector<RobotView> robots = {testing::Robot(0, 0.55, 0.55), testing::Robot(1, 1.55, 0.55)};
  const auto strategy = MakeStrategy(GetParam());
  strategy->Reset(3);
  int targets = 0;
  for (int step = 1; step <= 3; ++step) {
    for (const DecisionRecord& d :
         strategy->Decide(world.Context(robots, step), Deadline::Never())) {
      if (!d.target) continue;
      ++targets;
      const auto cell = world.map.geometry().CellOf(*d.target);
      ASSERT_TRUE(cell.has_value()) << "robot " << d.robot;
      EXPECT_EQ(world.map.At(*cell), kFree)
          << "robot " << d.robot << " sent to cell (" << cell->x << ", " << cell->y << ")";
      EXPECT_TRUE(world.costmap.IsTraversable(*cell, false)) << "robot " << d.robot;
      // Reachable: in the corridor or its doorway, the only known free space.
      EXPECT_TRUE(cell->y >= 2 && cell->y <= 9 && cell->x >= 2 && cell->x <= 38)
          << "robot " << d.robot << " sent to cell (" << cell->x << ", " << cell->y << ")";
      robots[static_cast<size_t>(d.robot.value)].past_goals.push_back(*d.target);
    }
  }
  EXPECT_GT(targets, 0);
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, DecideInThickWallMazeTest,
                         ::testing::ValuesIn(StrategyNames()),
                         [](const auto& info) { return info.param; });

INSTANTIATE_TEST_SUITE_P(AllStrategies, DecideOnLargeMapTest, ::testing::ValuesIn(StrategyNames()),
                         [](const auto& info) { return info.param; });

// The deadline contract (policy/strategy.h), for every strategy.
class DecideAgainstADeadlineTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DecideAgainstADeadlineTest, AnExpiredDeadlineStillGivesARecordPerRobotMarkedOutOfTime) {
  const auto world = ThickWallMaze();
  const std::vector<RobotView> robots = {testing::Robot(0, 0.55, 0.55),
                                         testing::Robot(1, 1.55, 0.55)};
  const auto strategy = MakeStrategy(GetParam());
  strategy->Reset(3);
  const auto records = strategy->Decide(world.Context(robots, 1), Deadline::In({}));
  ASSERT_EQ(records.size(), 2u);
  for (size_t k = 0; k < records.size(); ++k) {
    EXPECT_EQ(records[k].robot, robots[k].id);
    EXPECT_TRUE(records[k].out_of_time) << "robot " << k;
    EXPECT_FALSE(records[k].target.has_value()) << "robot " << k;
    EXPECT_EQ(records[k].no_target, NoTargetReason::kOutOfTime) << "robot " << k;
    EXPECT_EQ(records[k].pose, robots[k].pose);
  }
}

TEST_P(DecideAgainstADeadlineTest, ADeadlineThatNeverPassesChangesNothing) {
  const auto world = ThickWallMaze();
  const std::vector<RobotView> robots = {testing::Robot(0, 0.55, 0.55),
                                         testing::Robot(1, 1.55, 0.55)};
  const auto a = MakeStrategy(GetParam());
  const auto b = MakeStrategy(GetParam());
  a->Reset(3);
  b->Reset(3);
  const auto never = a->Decide(world.Context(robots, 1), Deadline::Never());
  const auto far = b->Decide(world.Context(robots, 1), Deadline::In(std::chrono::hours(1)));
  EXPECT_EQ(never, far);
  for (const DecisionRecord& r : never) {
    EXPECT_FALSE(r.out_of_time);
    EXPECT_EQ(r.target.has_value(), r.no_target == NoTargetReason::kNone);
    EXPECT_EQ(r.cell.kind, GetParam() == "voronoi" ? CellKind::kGeodesic : CellKind::kNone);
  }
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, DecideAgainstADeadlineTest,
                         ::testing::ValuesIn(StrategyNames()),
                         [](const auto& info) { return info.param; });

TEST(StrategyFactoryTest, ParametersReachOnlyAStrategyRegisteredToTakeThem) {
  std::string seen = "unset";
  RegisterStrategy(
      "test-with-parameters",
      [&seen](const StrategyOptions& options) {
        seen = options.parameters;
        return MakeStrategy("cost");
      },
      /*takes_parameters=*/true);
  MakeStrategy("test-with-parameters:depth=2:width=3");
  EXPECT_EQ(seen, "depth=2:width=3");
  MakeStrategy("test-with-parameters");
  EXPECT_EQ(seen, "");
  try {
    MakeStrategy("cost:depth=2");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("takes no parameters"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cost:depth=2"), std::string::npos) << e.what();
  }
}

TEST(CompleteOutOfTimeTest, FillsTheUndecidedAskingRobotsInIdOrder) {
  const auto world = ThickWallMaze();
  std::vector<RobotView> robots = {testing::Robot(0, 0.55, 0.55), testing::Robot(1, 1.55, 0.55),
                                   testing::Robot(2, 2.55, 0.55)};
  robots[1].needs_goal = false;
  const DecisionRecord decided = RecordFor(robots[2], Point2{3.0, 0.5});
  const auto records = CompleteOutOfTime(world.Context(robots, 1), {decided});
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].robot, RobotId(0));
  EXPECT_EQ(records[0].no_target, NoTargetReason::kOutOfTime);
  EXPECT_TRUE(records[0].out_of_time);
  EXPECT_EQ(records[1], decided);
}

}  // namespace
}  // namespace vorex
