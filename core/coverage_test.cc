#include "core/coverage.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/log_odds_map.h"
#include "core/test_maps.h"

namespace vorex {
namespace {

constexpr double kResolution = 0.5;  // [m/cell]

OccupancyGrid Draw(const std::vector<std::string>& rows) {
  return testing::DrawMap(rows, kResolution);
}

Point2 CentreOf(int x, int y) { return {(x + 0.5) * kResolution, (y + 0.5) * kResolution}; }

// Free space left of the wall is reachable from the start; the pocket right of it is not.
const std::vector<std::string> kTwoRooms = {
    "...#..",
    "...#..",
    "...#..",
};

TEST(ExplorableAreaTest, CountsFreeCellsConnectedToAStart) {
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(Draw(kTwoRooms), starts);
  EXPECT_EQ(area.cell_count(), 9);
  EXPECT_DOUBLE_EQ(area.area_m2(), 9 * 0.25);
  EXPECT_TRUE(area.Contains({2, 2}));
  EXPECT_FALSE(area.Contains({3, 0}));  // the wall
  EXPECT_FALSE(area.Contains({4, 0}));  // the unreachable pocket
}

TEST(ExplorableAreaTest, ExcludesPocketsReachableOnlyDiagonally) {
  const OccupancyGrid truth = Draw({
      "..#",
      ".#.",
  });
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(truth, starts);
  EXPECT_EQ(area.cell_count(), 3);
  EXPECT_FALSE(area.Contains({2, 0}));
}

TEST(ExplorableAreaTest, JoinsTheRegionsOfSeveralStarts) {
  const std::vector<Point2> starts = {CentreOf(0, 0), CentreOf(5, 2), CentreOf(1, 1)};
  const ExplorableArea area(Draw(kTwoRooms), starts);
  EXPECT_EQ(area.cell_count(), 15);
}

TEST(ExplorableAreaTest, IgnoresStartsOutsideTheMapOrOffFreeSpace) {
  const std::vector<Point2> starts = {{-1.0, 0.2}, CentreOf(3, 1), {100.0, 100.0}};
  const ExplorableArea area(Draw(kTwoRooms), starts);
  EXPECT_EQ(area.cell_count(), 0);
  EXPECT_EQ(area.area_m2(), 0.0);
  EXPECT_EQ(area.CoverageOf(Draw(kTwoRooms)), 0.0);
}

TEST(ExplorableAreaTest, IsEmptyWhenDefaultConstructed) {
  const ExplorableArea area;
  EXPECT_EQ(area.cell_count(), 0);
  EXPECT_EQ(area.CoverageOf(OccupancyGrid()), 0.0);
  EXPECT_EQ(area.OverlapOf({}), 0.0);
}

TEST(CoverageTest, IsZeroForAnUnknownMapAndOneForTheTruth) {
  const OccupancyGrid truth = Draw(kTwoRooms);
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(truth, starts);
  const OccupancyGrid unknown(truth.geometry(), kUnknown);
  EXPECT_EQ(area.CoverageOf(unknown), 0.0);
  EXPECT_EQ(area.CoverageOf(truth), 1.0);
}

TEST(CoverageTest, CountsOnlyExplorableCellsTheMapKnows) {
  const OccupancyGrid truth = Draw(kTwoRooms);
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(truth, starts);
  // Knows 3 explorable cells, a wall cell and the unreachable pocket: only the 3 count.
  const OccupancyGrid map = Draw({
      "...#..",
      "??????",
      "??????",
  });
  EXPECT_DOUBLE_EQ(area.CoverageOf(map), 3.0 / 9.0);
  // A known obstacle where truth is free still counts as explored.
  OccupancyGrid wrong = Draw({"??????", "??????", "??????"});
  wrong.Set({0, 0}, kOccupied);
  EXPECT_DOUBLE_EQ(area.CoverageOf(wrong), 1.0 / 9.0);
}

TEST(OverlapTest, IsOneForIdenticalMaps) {
  const OccupancyGrid truth = Draw(kTwoRooms);
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(truth, starts);
  const OccupancyGrid a = Draw({"...#..", "??????", "??????"});
  const OccupancyGrid b = a;
  const std::vector<const OccupancyGrid*> maps = {&a, &b};
  EXPECT_EQ(area.OverlapOf(maps), 1.0);
}

TEST(OverlapTest, IsZeroForDisjointMaps) {
  const OccupancyGrid truth = Draw(kTwoRooms);
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(truth, starts);
  const OccupancyGrid a = Draw({"...#..", "??????", "??????"});
  const OccupancyGrid b = Draw({"??????", "...???", "??????"});
  const std::vector<const OccupancyGrid*> maps = {&a, &b};
  EXPECT_EQ(area.OverlapOf(maps), 0.0);
}

TEST(OverlapTest, IsTheSharedShareOfTheExploredArea) {
  const OccupancyGrid truth = Draw(kTwoRooms);
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(truth, starts);
  const OccupancyGrid a = Draw({"...#..", "..????", "??????"});  // 5 explorable cells
  const OccupancyGrid b = Draw({"..????", "...???", "??????"});  // 5 explorable cells
  const OccupancyGrid c = Draw({"??????", "??????", "?.????"});  // 1 explorable cell
  const std::vector<const OccupancyGrid*> maps = {&a, &b, &c};
  // Explored: rows 0 and 1 (6 cells) + (1,2) = 7; shared by >= 2: (0,0) (1,0) (0,1) (1,1) = 4.
  EXPECT_DOUBLE_EQ(area.OverlapOf(maps), 4.0 / 7.0);
}

TEST(OverlapTest, IsZeroWhenNothingIsExploredOrForOneRobot) {
  const OccupancyGrid truth = Draw(kTwoRooms);
  const std::vector<Point2> starts = {CentreOf(0, 0)};
  const ExplorableArea area(truth, starts);
  const OccupancyGrid unknown(truth.geometry(), kUnknown);
  const std::vector<const OccupancyGrid*> none = {&unknown, &unknown};
  EXPECT_EQ(area.OverlapOf(none), 0.0);
  const std::vector<const OccupancyGrid*> one = {&truth};
  EXPECT_EQ(area.OverlapOf(one), 0.0);
}

TEST(KnownShareTest, IsKnownCellsOverAllCellsAndFreeAreaIsFreeCellsTimesCellArea) {
  const GridGeometry geometry(0.1, {0.0, 0.0}, {20, 10});
  LogOddsMap map(geometry);
  EXPECT_EQ(KnownShare(map), 0.0);
  EXPECT_EQ(ExploredFreeArea(map), 0.0);
  LaserScan scan;
  scan.range_min = 0.05;
  scan.range_max = 1.0;
  scan.ranges = {0.5f};
  // Twice: clears cells (2..6, 5) to log-odds -0.8 (free), hits cell (7, 5) (occupied).
  map.Integrate({0.25, 0.55, 0.0}, scan);
  map.Integrate({0.25, 0.55, 0.0}, scan);
  const OccupancyGrid grid = map.ToOccupancyGrid();
  int64_t free = 0;
  for (int8_t v : grid.data()) free += v == kFree ? 1 : 0;
  ASSERT_EQ(grid.CountKnown(), 6);
  ASSERT_EQ(free, 5);
  EXPECT_EQ(KnownShare(map), 6.0 / 200.0);
  EXPECT_EQ(ExploredFreeArea(map), static_cast<double>(free) * 0.1 * 0.1);
  EXPECT_GT(ExploredFreeArea(map), 0.0);
  EXPECT_EQ(KnownShare(LogOddsMap()), 0.0) << "an empty grid counts as one cell";
}

}  // namespace
}  // namespace vorex
