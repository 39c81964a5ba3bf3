#include "core/frontier.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/test_maps.h"

namespace vorex {
namespace {

constexpr double kResolution = 0.1;  // [m/cell]

OccupancyGrid Draw(const std::vector<std::string>& rows) {
  return testing::DrawMap(rows, kResolution);
}

// A costmap with no inflation: obstacles lethal, unknown 255, free 0.
Costmap Uninflated(const OccupancyGrid& map) {
  InflationParams params;
  params.robot_radius = 0.0;
  params.inflation_radius = 0.0;
  return InflateObstacles(map, params);
}

std::vector<Frontier> Find(const OccupancyGrid& map, std::vector<Cell> robots,
                           int min_cluster_size = 1) {
  FrontierOptions options;
  options.min_cluster_size = min_cluster_size;
  return FindFrontiers(map, Uninflated(map), robots, options);
}

TEST(FrontierTest, FindsNothingOnAFullyKnownMap) {
  const OccupancyGrid map = Draw({"#####", "#...#", "#####"});
  EXPECT_TRUE(Find(map, {{1, 1}}).empty());
}

TEST(FrontierTest, FindsNothingOnAnAllUnknownOrEmptyMap) {
  EXPECT_TRUE(Find(Draw({"???", "???"}), {{1, 1}}).empty());
  const OccupancyGrid empty(GridGeometry(kResolution, {0.0, 0.0}, {0, 0}));
  EXPECT_TRUE(FindFrontiers(empty, Costmap(empty.geometry(), {}), {}).empty());
}

TEST(FrontierTest, FrontierCellsAreUnknownWithAFree4Neighbour) {
  // The unknown cell (3,0) touches free only diagonally: not a frontier.
  const OccupancyGrid map = Draw({
      "..#?",
      "...#",
  });
  const std::vector<Frontier> frontiers = Find(map, {{0, 0}});
  EXPECT_TRUE(frontiers.empty());

  const OccupancyGrid open = Draw({"..??"});
  const std::vector<Frontier> one = Find(open, {{0, 0}});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].cells, (std::vector<Cell>{{2, 0}}));
}

TEST(FrontierTest, MergesDiagonallyTouchingCellsInto8ConnectedClusters) {
  // Frontier cells (2,0) and (3,1) touch diagonally: one cluster.
  const OccupancyGrid map = Draw({
      "..?#",
      "...?",
      "....",
  });
  const std::vector<Frontier> frontiers = Find(map, {{0, 0}});
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_EQ(frontiers[0].cells, (std::vector<Cell>{{2, 0}, {3, 1}}));
}

TEST(FrontierTest, SplitsClustersThatDoNotTouch) {
  const OccupancyGrid map = Draw({
      "?#???#?",
      ".......",
      ".......",
  });
  const std::vector<Frontier> frontiers = Find(map, {{3, 2}});
  ASSERT_EQ(frontiers.size(), 3u);
  // Sorted by smallest cell index.
  EXPECT_EQ(frontiers[0].cells, (std::vector<Cell>{{0, 0}}));
  EXPECT_EQ(frontiers[1].cells, (std::vector<Cell>{{2, 0}, {3, 0}, {4, 0}}));
  EXPECT_EQ(frontiers[2].cells, (std::vector<Cell>{{6, 0}}));
}

TEST(FrontierTest, DropsClustersSmallerThanTheMinimumSize) {
  const OccupancyGrid map = Draw({
      "?#???#??",
      "........",
  });
  const std::vector<Frontier> frontiers = Find(map, {{0, 1}}, 3);
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_EQ(frontiers[0].size(), 3);
  EXPECT_EQ(Find(map, {{0, 1}}, 2).size(), 2u);
  EXPECT_EQ(Find(map, {{0, 1}}, 1).size(), 3u);
}

TEST(FrontierTest, CentroidIsTheMeanOfCellCentres) {
  const OccupancyGrid map = Draw({
      "......",
      "......",
      "##???#",
  });
  const std::vector<Frontier> frontiers = Find(map, {{0, 0}});
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_DOUBLE_EQ(frontiers[0].centroid.x, 0.35);  // cells 2..4, centre of cell 3
  EXPECT_DOUBLE_EQ(frontiers[0].centroid.y, 0.25);
}

TEST(FrontierTest, CentroidUsesTheMapOrigin) {
  OccupancyGrid map(GridGeometry(0.5, {-2.0, 1.0}, {3, 1}), kFree);
  map.Set({2, 0}, kUnknown);
  const Costmap costmap = Uninflated(map);
  const std::vector<Cell> robots = {{0, 0}};
  const std::vector<Frontier> frontiers = FindFrontiers(map, costmap, robots, {1});
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_DOUBLE_EQ(frontiers[0].centroid.x, -0.75);
  EXPECT_DOUBLE_EQ(frontiers[0].centroid.y, 1.25);
}

TEST(FrontierTest, NearestReachableIsTheFreeCellAtTheFrontierEdgeNearestTheCentroid) {
  const OccupancyGrid map = Draw({
      ".......",
      ".......",
      ".......",
      "#?????#",
  });
  const std::vector<Frontier> frontiers = Find(map, {{0, 0}});
  ASSERT_EQ(frontiers.size(), 1u);
  ASSERT_TRUE(frontiers[0].nearest_reachable.has_value());
  EXPECT_EQ(*frontiers[0].nearest_reachable, (Cell{3, 2}));
}

TEST(FrontierTest, UnreachableFrontierBehindAWallHasNoGoal) {
  const OccupancyGrid map = Draw({
      "....#...?",
      "....#...?",
      "....#...?",
  });
  const std::vector<Frontier> frontiers = Find(map, {{0, 1}});
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_FALSE(frontiers[0].nearest_reachable.has_value());

  // The same frontier with a robot on the other side of the wall has one.
  const std::vector<Frontier> other_side = Find(map, {{0, 1}, {6, 1}});
  ASSERT_EQ(other_side.size(), 1u);
  EXPECT_EQ(other_side[0].nearest_reachable, (Cell{7, 1}));
}

TEST(FrontierTest, DoesNotReachThroughADiagonalGap) {
  // Free cells (3,1) and (4,2) touch only at a corner between two obstacles.
  const OccupancyGrid map = Draw({
      "...#.?",
      "...#.?",
      "....#.",
      "....#.",
  });
  const std::vector<Frontier> frontiers = Find(map, {{0, 0}});
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_FALSE(frontiers[0].nearest_reachable.has_value());
}

TEST(FrontierTest, FallsBackToTheNearestReachableCellOfTheBorderingFreeSpace) {
  // The frontier is at the end of a corridor the inflation closes; the robot can still get
  // into the room in front of it.
  OccupancyGrid map(GridGeometry(0.05, {0.0, 0.0}, {40, 21}), kFree);
  for (int x = 20; x < 40; ++x) {
    for (int y = 0; y < 21; ++y) {
      if (y < 9 || y > 11) map.Set({x, y}, kOccupied);
    }
  }
  for (int y = 9; y <= 11; ++y) map.Set({39, y}, kUnknown);
  InflationParams params;
  params.robot_radius = 0.1;  // 2 cells: the 3-cell corridor is fully inscribed
  params.inflation_radius = 0.3;
  const Costmap costmap = InflateObstacles(map, params);
  const std::vector<Cell> robots = {{5, 10}};
  const std::vector<Frontier> frontiers = FindFrontiers(map, costmap, robots);
  ASSERT_EQ(frontiers.size(), 1u);
  ASSERT_TRUE(frontiers[0].nearest_reachable.has_value());
  const Cell goal = *frontiers[0].nearest_reachable;
  EXPECT_TRUE(costmap.IsTraversable(goal, false));
  EXPECT_EQ(goal.y, 10);  // on the corridor's axis, just before the inflation closes it
  EXPECT_LT(goal.x, 20);
  EXPECT_GE(goal.x, 16);
}

TEST(FrontierTest, RobotCellSeedsReachabilityEvenWhenInscribed) {
  OccupancyGrid map(GridGeometry(0.05, {0.0, 0.0}, {20, 5}), kFree);
  for (int x = 0; x < 20; ++x) map.Set({x, 0}, kOccupied);
  for (int y = 0; y < 5; ++y) map.Set({19, y}, kUnknown);
  InflationParams params;
  params.robot_radius = 0.06;
  params.inflation_radius = 0.06;
  const Costmap costmap = InflateObstacles(map, params);
  const std::vector<Cell> robots = {{5, 1}};  // next to the wall: inscribed
  ASSERT_FALSE(costmap.IsTraversable(robots[0], false));
  const std::vector<Frontier> frontiers = FindFrontiers(map, costmap, robots);
  ASSERT_EQ(frontiers.size(), 1u);
  ASSERT_TRUE(frontiers[0].nearest_reachable.has_value());
  EXPECT_EQ(frontiers[0].nearest_reachable->x, 18);
}

TEST(FrontierTest, IgnoresRobotsOutsideTheGrid) {
  const OccupancyGrid map = Draw({"...?"});
  const std::vector<Frontier> frontiers = Find(map, {{-3, 0}, {10, 10}});
  ASSERT_EQ(frontiers.size(), 1u);
  EXPECT_FALSE(frontiers[0].nearest_reachable.has_value());
}

TEST(FrontierTest, FindsReachableClustersOnA400By400Map) {
  // Known disc of radius 150 cells in an unknown 400 x 400 map, with obstacle posts.
  OccupancyGrid map(GridGeometry(0.05, {0.0, 0.0}, {400, 400}), kUnknown);
  for (int y = 0; y < 400; ++y) {
    for (int x = 0; x < 400; ++x) {
      if ((x - 200) * (x - 200) + (y - 200) * (y - 200) > 150 * 150) continue;
      map.Set({x, y}, (x % 37 == 0 && y % 29 < 10) ? kOccupied : kFree);
    }
  }
  const Costmap costmap = InflateObstacles(map, {});
  const std::vector<Cell> robots = {{200, 200}, {120, 210}};
  std::vector<Frontier> frontiers;
  frontiers = FindFrontiers(map, costmap, robots);
  ASSERT_FALSE(frontiers.empty());
  for (const Frontier& f : frontiers) EXPECT_TRUE(f.nearest_reachable.has_value());
}

TEST(FrontierTest, IsDeterministic) {
  const OccupancyGrid map = Draw({
      "?..?..?",
      ".......",
      "?..#..?",
  });
  const std::vector<Frontier> a = Find(map, {{1, 1}, {5, 1}});
  const std::vector<Frontier> b = Find(map, {{5, 1}, {1, 1}});
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].cells, b[i].cells);
    EXPECT_EQ(a[i].nearest_reachable, b[i].nearest_reachable);
  }
}

TEST(ClusterFrontiersTest, FindsTheClustersWithCentroidsAndNoGoals) {
  const OccupancyGrid map = Draw({
      "?#???#?",
      ".......",
      "....#..",
  });
  FrontierOptions options;
  options.min_cluster_size = 1;
  const std::vector<Frontier> clusters = ClusterFrontiers(map, options);
  ASSERT_EQ(clusters.size(), 3u);
  EXPECT_EQ(clusters[1].cells, (std::vector<Cell>{{2, 0}, {3, 0}, {4, 0}}));
  EXPECT_DOUBLE_EQ(clusters[1].centroid.x, 0.35);
  EXPECT_DOUBLE_EQ(clusters[1].centroid.y, 0.05);
  for (const Frontier& f : clusters) EXPECT_FALSE(f.nearest_reachable.has_value());
  options.min_cluster_size = 2;
  EXPECT_EQ(ClusterFrontiers(map, options).size(), 1u);
  EXPECT_TRUE(ClusterFrontiers(OccupancyGrid(GridGeometry(0.1, {0.0, 0.0}, {0, 0}))).empty());
}

TEST(FrontierGoalChooserTest, ReachableCellsArePassableKnownFreeCellsConnectedToARobot) {
  const OccupancyGrid map = Draw({"...#..?", "...#...", "...#..."});
  const std::vector<Cell> robots = {{0, 1}, {-1, 0}};  // the second is outside the grid
  const Costmap costmap = Uninflated(map);
  const FrontierGoalChooser chooser(map, costmap, robots);
  EXPECT_TRUE(chooser.IsReachable({0, 1}));
  EXPECT_TRUE(chooser.IsReachable({2, 2}));
  EXPECT_FALSE(chooser.IsReachable({3, 1}));  // the wall
  EXPECT_FALSE(chooser.IsReachable({5, 1}));  // behind it
  EXPECT_FALSE(chooser.IsReachable({6, 0}));  // unknown
  EXPECT_FALSE(chooser.IsReachable({7, 0}));  // outside the grid
  EXPECT_FALSE(FrontierGoalChooser().IsReachable({0, 0}));
}

TEST(FrontierGoalChooserTest, ARobotCellSeedsTheFillButIsNotItselfAGoalWhenInscribed) {
  const OccupancyGrid map = Draw({"....", "....", "####"});
  InflationParams params;
  params.robot_radius = 0.1;  // one cell: row 1 is inscribed, row 0 free
  params.inflation_radius = 0.1;
  const Costmap costmap = InflateObstacles(map, params);
  ASSERT_FALSE(costmap.IsTraversable({1, 1}, false));
  ASSERT_TRUE(costmap.IsTraversable({1, 0}, false));
  const std::vector<Cell> robots = {{1, 1}};
  const FrontierGoalChooser chooser(map, costmap, robots);
  EXPECT_FALSE(chooser.IsReachable({1, 1}));
  EXPECT_TRUE(chooser.IsReachable({1, 0}));
  EXPECT_TRUE(chooser.IsReachable({3, 0}));
}

TEST(FrontierGoalChooserTest, GoalOfFollowsTheThreeRulesAndResetStartsOver) {
  const OccupancyGrid map = Draw({
      "....#...?",
      "....#...?",
      "....#...?",
  });
  const Costmap costmap = Uninflated(map);
  const std::vector<Frontier> clusters = ClusterFrontiers(map);
  ASSERT_EQ(clusters.size(), 1u);
  FrontierGoalChooser chooser;
  EXPECT_EQ(chooser.GoalOf(clusters[0]), std::nullopt);  // before the first Reset
  const std::vector<Cell> west = {{0, 1}};
  chooser.Reset(map, costmap, west);
  EXPECT_EQ(chooser.GoalOf(clusters[0]), std::nullopt);  // rule 3: behind the wall
  const std::vector<Cell> east = {{6, 0}};
  chooser.Reset(map, costmap, east);
  EXPECT_EQ(chooser.GoalOf(clusters[0]), (Cell{7, 1}));  // rule 1: at the frontier's edge
  EXPECT_FALSE(chooser.IsReachable({0, 1}));
}

TEST(FrontierGoalChooserTest, GoalOfFallsBackToTheBorderedFreeSpace) {
  // Free space the frontier borders, with only its far end passable after inflation: rule 2.
  OccupancyGrid map(GridGeometry(0.05, {0.0, 0.0}, {12, 5}), kOccupied);
  for (int x = 0; x < 11; ++x) map.Set({x, 2}, kFree);
  for (int x = 0; x < 3; ++x) {
    for (int y = 0; y < 5; ++y) map.Set({x, y}, kFree);
  }
  map.Set({11, 2}, kUnknown);
  InflationParams params;
  params.robot_radius = 0.05;  // the 1-cell corridor is inscribed, the 3-cell room is not
  params.inflation_radius = 0.05;
  const Costmap costmap = InflateObstacles(map, params);
  ASSERT_FALSE(costmap.IsTraversable({10, 2}, false));
  ASSERT_FALSE(costmap.IsTraversable({3, 2}, false));
  ASSERT_TRUE(costmap.IsTraversable({2, 2}, false));  // its obstacles are diagonal neighbours
  FrontierOptions options;
  options.min_cluster_size = 1;
  const std::vector<Frontier> clusters = ClusterFrontiers(map, options);
  ASSERT_EQ(clusters.size(), 1u);
  const std::vector<Cell> robots = {{1, 2}};
  FrontierGoalChooser chooser(map, costmap, robots);
  const std::optional<Cell> goal = chooser.GoalOf(clusters[0]);
  ASSERT_TRUE(goal.has_value());
  EXPECT_TRUE(chooser.IsReachable(*goal));
  EXPECT_EQ(*goal, (Cell{2, 2}));  // the room's passable cell nearest the frontier
}

TEST(FrontierTest, FindFrontiersIsClusteringThenGoalChoice) {
  OccupancyGrid map(GridGeometry(0.05, {-3.0, 2.0}, {200, 160}), kUnknown);
  for (int y = 10; y < 150; ++y) {
    for (int x = 10; x < 190; ++x) {
      if ((x - 100) * (x - 100) + (y - 80) * (y - 80) > 70 * 70 + (x % 13) * 40) continue;
      map.Set({x, y}, (x % 31 == 0 && y % 23 < 12) ? kOccupied : kFree);
    }
  }
  const Costmap costmap = InflateObstacles(map, {});
  const std::vector<Cell> robots = {{100, 80}, {40, 85}};
  const std::vector<Frontier> found = FindFrontiers(map, costmap, robots);
  std::vector<Frontier> composed = ClusterFrontiers(map);
  FrontierGoalChooser chooser(map, costmap, robots);
  for (Frontier& f : composed) f.nearest_reachable = chooser.GoalOf(f);
  ASSERT_FALSE(found.empty());
  ASSERT_EQ(found.size(), composed.size());
  for (size_t i = 0; i < found.size(); ++i) {
    EXPECT_EQ(found[i].cells, composed[i].cells);
    EXPECT_EQ(found[i].centroid, composed[i].centroid);
    EXPECT_EQ(found[i].nearest_reachable, composed[i].nearest_reachable);
  }
}

}  // namespace
}  // namespace vorex
