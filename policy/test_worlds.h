#pragma once
// Small hand-made merged maps for the strategy tests: rooms of known free space walled by
// occupied cells, with doorways open to unknown space. Test-only, header-only.

#include <cmath>
#include <optional>
#include <vector>

#include "core/costmap.h"
#include "core/occupancy_grid.h"
#include "policy/strategy.h"

namespace vorex::testing {

// A map and its costmap, as the decision server holds them.
struct TestWorld {
  OccupancyGrid map;
  Costmap costmap;

  DecisionContext Context(std::span<const RobotView> robots, int step = 1) const {
    return DecisionContext{map, costmap, robots, step, 0.0};
  }
};

// An all-unknown grid of "width" x "height" cells at "resolution" [m/cell], origin (0, 0).
inline OccupancyGrid UnknownGrid(int width, int height, double resolution = 0.1) {
  return OccupancyGrid(GridGeometry(resolution, {0.0, 0.0}, {width, height}), kUnknown);
}

// Sets the cells [x0, x1] x [y0, y1] (inclusive) to "value".
inline void FillCells(OccupancyGrid& map, int x0, int y0, int x1, int y1, int8_t value) {
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) map.Set({x, y}, value);
  }
}

// A free room with interior [x0, x1] x [y0, y1] and a one-cell wall around it.
inline void AddRoom(OccupancyGrid& map, int x0, int y0, int x1, int y1) {
  FillCells(map, x0 - 1, y0 - 1, x1 + 1, y1 + 1, kOccupied);
  FillCells(map, x0, y0, x1, y1, kFree);
}

inline TestWorld MakeWorld(OccupancyGrid map) {
  Costmap costmap = InflateObstacles(map, InflationParams{});
  return TestWorld{std::move(map), std::move(costmap)};
}

// 60 x 40 cells at 0.1 m: one room (interior x 5..55, y 5..35) with a doorway of
// "left_door" cells in its left wall (x = 4) and one of "right_door" cells in its right wall
// (x = 56), both centred on y = 20; a size of 0 leaves that wall closed.
inline TestWorld TwoDoorRoom(int left_door = 5, int right_door = 5) {
  OccupancyGrid map = UnknownGrid(60, 40);
  AddRoom(map, 5, 5, 55, 35);
  if (left_door > 0)
    FillCells(map, 4, 20 - left_door / 2, 4, 20 - left_door / 2 + left_door - 1, kFree);
  if (right_door > 0) {
    FillCells(map, 56, 20 - right_door / 2, 56, 20 - right_door / 2 + right_door - 1, kFree);
  }
  return MakeWorld(std::move(map));
}

// A room of 6 m x 4 m (interior cells 20..80 x 10..50) with seven doors to unknown space: more
// frontiers than a small candidate set holds.
inline TestWorld ManyDoorRoom() {
  auto map = UnknownGrid(100, 60);
  AddRoom(map, 20, 10, 80, 50);
  for (int y : {15, 30, 45}) FillCells(map, 19, y - 2, 19, y + 2, kFree);
  for (int x : {35, 65}) FillCells(map, x - 2, 51, x + 2, 51, kFree);
  FillCells(map, 81, 28, 81, 32, kFree);
  FillCells(map, 50, 9, 52, 9, kFree);
  return MakeWorld(std::move(map));
}

inline RobotView Robot(int id, double x, double y, bool needs_goal = true) {
  RobotView view;
  view.id = RobotId(id);
  view.pose = {x, y, 0.0};
  view.needs_goal = needs_goal;
  return view;
}

// True when "p" [m] lies on a cell the costmap marks traversable and the map known free.
inline bool OnTraversableFreeCell(const TestWorld& world, Point2 p) {
  const auto cell = world.map.geometry().CellOf(p);
  return cell && world.costmap.IsTraversable(*cell, false) && world.map.IsFree(*cell);
}

// The distance [m] from "p" to the nearest unknown cell with a free 4-neighbour.
inline double DistanceToFrontierCell(const OccupancyGrid& map, Point2 p) {
  const GridGeometry& g = map.geometry();
  double best = INFINITY;
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const Cell c{x, y};
      if (!map.IsUnknown(c)) continue;
      const Cell n[4] = {{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}};
      bool frontier = false;
      for (const Cell m : n) frontier = frontier || (g.Contains(m) && map.IsFree(m));
      if (frontier) best = std::min(best, Distance(g.CenterOf(c), p));
    }
  }
  return best;
}

}  // namespace vorex::testing
