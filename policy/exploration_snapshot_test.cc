#include "policy/exploration_snapshot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "policy/test_worlds.h"

namespace vorex {
namespace {

using testing::OnTraversableFreeCell;
using testing::Robot;

// "count" robots on distinct traversable free cells of "world", drawn with "seed".
std::vector<RobotView> RandomFleet(const testing::TestWorld& world, int count, uint64_t seed) {
  const GridGeometry& g = world.map.geometry();
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> x(0, g.width() - 1), y(0, g.height() - 1);
  std::vector<RobotView> robots;
  while (static_cast<int>(robots.size()) < count) {
    const Point2 p = g.CenterOf({x(rng), y(rng)});
    if (OnTraversableFreeCell(world, p))
      robots.push_back(Robot(static_cast<int>(robots.size()), p.x, p.y));
  }
  return robots;
}

TEST(ExplorationSnapshotTest, CompleteFieldsGrownOnThePoolEqualTheFullFields) {
  const auto world = testing::ManyDoorRoom();
  for (uint64_t seed : {1u, 2u, 3u}) {
    const std::vector<RobotView> robots = RandomFleet(world, 9, seed);
    SnapshotOptions options;
    options.fields_for_all_robots = true;
    const ExplorationSnapshot snapshot = MakeExplorationSnapshot(world.Context(robots), options);
    ASSERT_EQ(snapshot.robots.size(), robots.size());
    for (const RobotField& robot : snapshot.robots) {
      ASSERT_TRUE(robot.start.has_value());
      ASSERT_TRUE(robot.computed());
      const DistanceField full =
          ComputeDistanceField(world.costmap, *robot.start, ExplorationPlanOptions());
      for (int64_t i = 0; i < world.map.geometry().cell_count(); ++i) {
        const Cell c = world.map.geometry().CellAt(i);
        EXPECT_EQ(robot.Reachable(c), full.Reachable(c));
        const double expected = full.Reachable(c) ? full.At(c) : INFINITY;
        EXPECT_EQ(robot.PathCost(c), expected) << "seed " << seed << " cell " << c.x << "," << c.y;
      }
    }
  }
}

TEST(ExplorationSnapshotTest, AReachabilityOnlySnapshotAnswersAsTheFieldsWithoutAny) {
  const auto world = testing::ManyDoorRoom();
  const GridGeometry& g = world.map.geometry();
  int reachable = 0, unreachable = 0;
  for (uint64_t seed : {1u, 2u, 3u}) {
    std::vector<RobotView> robots = RandomFleet(world, 9, seed);
    for (size_t r = 0; r < robots.size(); r += 3) robots[r].needs_goal = false;  // no field
    const DecisionContext context = world.Context(robots);
    SnapshotOptions options;
    options.reachability_only = true;
    const ExplorationSnapshot only = MakeExplorationSnapshot(context, options);
    const ExplorationSnapshot fields = MakeExplorationSnapshot(context);
    ASSERT_EQ(only.candidates.size(), fields.candidates.size());
    for (size_t i = 0; i < only.candidates.size(); ++i) {
      EXPECT_EQ(only.candidates[i].goal_cell, fields.candidates[i].goal_cell);
      EXPECT_EQ(only.candidates[i].frontier_index, fields.candidates[i].frontier_index);
    }
    for (size_t r = 0; r < robots.size(); ++r) {
      const RobotField& a = only.robots[r];
      const RobotField& b = fields.robots[r];
      EXPECT_FALSE(a.computed());
      EXPECT_EQ(a.component != 0, b.computed()) << "seed " << seed << " robot " << r;
      for (int y = -1; y <= g.height(); ++y) {
        for (int x = -1; x <= g.width(); ++x) {
          const Cell c{x, y};
          ASSERT_EQ(a.Reachable(c), b.Reachable(c)) << "seed " << seed << " cell " << x << "," << y;
          EXPECT_EQ(a.PathCost(c), INFINITY);
          (b.Reachable(c) ? reachable : unreachable) += 1;
        }
      }
    }
  }
  EXPECT_GT(reachable, 1000);
  EXPECT_GT(unreachable, 1000);
}

TEST(ExplorationSnapshotTest, NearestGoalsFromPregrownLazyFieldsEqualThoseFromCompleteFields) {
  // The first NearestFrontierGoal grows every lazy field in parallel; robot after robot, with
  // each goal taken in turn (as NearestStrategy decides), the goals must be those that complete
  // fields give.
  const auto world = testing::ManyDoorRoom();
  const GridGeometry& g = world.map.geometry();
  int goals = 0;
  for (uint64_t seed : {4u, 5u, 6u, 7u}) {
    const std::vector<RobotView> robots = RandomFleet(world, 12, seed);
    const DecisionContext context = world.Context(robots);
    SnapshotOptions lazy_options;
    lazy_options.complete_fields = false;
    const ExplorationSnapshot lazy = MakeExplorationSnapshot(context, lazy_options);
    const ExplorationSnapshot complete = MakeExplorationSnapshot(context);
    TakenGoals lazy_taken(context), complete_taken(context);
    for (size_t r = 0; r < robots.size(); ++r) {
      const std::optional<Point2> a = NearestFrontierGoal(lazy, lazy.robots[r], lazy_taken, g);
      const std::optional<Point2> b =
          NearestFrontierGoal(complete, complete.robots[r], complete_taken, g);
      ASSERT_EQ(a.has_value(), b.has_value()) << "seed " << seed << " robot " << r;
      if (!a) continue;
      EXPECT_EQ(*a, *b) << "seed " << seed << " robot " << r;
      lazy_taken.Add(robots[r].id, *a);
      complete_taken.Add(robots[r].id, *b);
      ++goals;
    }
    EXPECT_TRUE(lazy.fields_pregrown);
  }
  EXPECT_GT(goals, 20);
}

// The definition IsTaken remembers its answers for.
bool TakenByBruteForce(const std::vector<std::pair<RobotId, Point2>>& goals, RobotId self,
                       Point2 goal, const Frontier& frontier, const GridGeometry& g) {
  for (const auto& [robot, at] : goals) {
    if (robot == self) continue;
    if (Distance(at, goal) < 1.0 || MinDistanceToCells(g, at, frontier.cells) < 0.5) return true;
  }
  return false;
}

TEST(TakenGoalsTest, RemembersNoStaleAnswerAsGoalsAreAddedAndRobotsChange) {
  const auto world = testing::ManyDoorRoom();
  const GridGeometry& g = world.map.geometry();
  int taken = 0, free = 0;
  for (uint64_t seed : {8u, 9u, 10u}) {
    std::vector<RobotView> robots = RandomFleet(world, 10, seed);
    std::vector<std::pair<RobotId, Point2>> goals;
    std::mt19937_64 rng(seed);
    for (size_t r = 0; r < robots.size(); r += 4) {  // robots driving to a goal already
      robots[r].needs_goal = false;
      robots[r].goal = robots[(r + 1) % robots.size()].pose.position();
      goals.emplace_back(robots[r].id, *robots[r].goal);
    }
    const DecisionContext context = world.Context(robots);
    const ExplorationSnapshot snapshot = MakeExplorationSnapshot(context);
    ASSERT_GT(snapshot.candidates.size(), 3u);
    TakenGoals memo(context);
    std::uniform_int_distribution<size_t> pick(0, snapshot.candidates.size() - 1);
    for (int round = 0; round < 6; ++round) {
      for (const RobotView& v : robots) {  // every robot asks about every candidate
        for (const FrontierCandidate& c : snapshot.candidates) {
          const Frontier& f = snapshot.frontiers[c.frontier_index];
          const bool want = TakenByBruteForce(goals, v.id, c.goal, f, g);
          EXPECT_EQ(memo.IsTaken(v.id, c.goal, &f, g), want) << seed << " " << round;
          (want ? taken : free) += 1;
        }
      }
      // A robot takes a candidate's goal, as a strategy's Decide does.
      const RobotId who = robots[static_cast<size_t>(round) % robots.size()].id;
      const Point2 at = snapshot.candidates[pick(rng)].goal;
      memo.Add(who, at);
      goals.emplace_back(who, at);
    }
  }
  EXPECT_GT(taken, 200);
  EXPECT_GT(free, 200);
}

// A snapshot given the round's components (DecisionContext::components, the coordinator's)
// is the one it makes with its own, and labels the shared components for later readers.
TEST(ExplorationSnapshotTest, SharedComponentsGiveTheSameSnapshot) {
  const auto world = testing::ManyDoorRoom();
  for (uint64_t seed : {11u, 12u}) {
    const std::vector<RobotView> robots = RandomFleet(world, 6, seed);
    DecisionContext context = world.Context(robots);
    const ExplorationSnapshot own = MakeExplorationSnapshot(context);
    TraversableComponents components(world.costmap, ExplorationPlanOptions());
    context.components = &components;
    const ExplorationSnapshot shared = MakeExplorationSnapshot(context);
    EXPECT_EQ(shared.components, &components);
    ASSERT_EQ(own.candidates.size(), shared.candidates.size());
    for (size_t i = 0; i < own.candidates.size(); ++i) {
      EXPECT_EQ(own.candidates[i].goal_cell, shared.candidates[i].goal_cell);
    }
    for (size_t r = 0; r < robots.size(); ++r) {
      ASSERT_TRUE(shared.robots[r].start.has_value());
      EXPECT_NE(components.ComponentOf(*shared.robots[r].start), 0u);
      for (const FrontierCandidate& c : own.candidates) {
        EXPECT_EQ(own.robots[r].PathCost(c.goal_cell), shared.robots[r].PathCost(c.goal_cell));
      }
    }
  }
}

}  // namespace
}  // namespace vorex
