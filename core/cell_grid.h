#pragma once
// A geodesic decision cell (core/decision_record.h: map cells as row runs) as an occupancy grid,
// the form in which viewers draw a region made of map cells (the MCAP export's and the live
// view's /<robot>/cell_grid, proto/ros2_messages.h).

#include <optional>
#include <span>

#include "core/decision_record.h"
#include "core/grid_geometry.h"
#include "core/occupancy_grid.h"

namespace vorex {

inline constexpr int8_t kCellGridInside = 100;  // a map cell of the robot's cell
inline constexpr int8_t kCellGridOutside = 0;   // any other map cell of the grid

// The cells of "runs" (in "map_geometry", the grid of the decision's merged map) as a grid of
// "map_geometry"'s resolution covering exactly the bounding box of the runs' cells that lie in
// "map_geometry": its origin [m] is the box's lower-left outer corner, kCellGridInside on the
// runs' cells, kCellGridOutside elsewhere. The parts of runs outside "map_geometry" are dropped;
// nullopt when no cell is left (no runs, or none in the map).
std::optional<OccupancyGrid> CellGridOf(std::span<const CellRun> runs,
                                        const GridGeometry& map_geometry);

}  // namespace vorex
