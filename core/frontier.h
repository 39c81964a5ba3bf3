#pragma once
// Frontier detection (Yamauchi 1997): a frontier cell is an unknown cell with a free
// 4-neighbour; frontiers are clusters of frontier cells by 8-connectivity.

#include <optional>
#include <span>
#include <vector>

#include "core/costmap.h"
#include "core/occupancy_grid.h"

namespace vorex {

struct Frontier {
  std::vector<Cell> cells;  // the frontier cells of this cluster
  Point2 centroid;          // [m], mean of the cells' centres
  // The traversable known-free cell (on the costmap) nearest to the centroid that is connected
  // to one of the robots, or nullopt when none is.
  std::optional<Cell> nearest_reachable;
  int size() const { return static_cast<int>(cells.size()); }
};

struct FrontierOptions {
  int min_cluster_size = 3;  // [cells]; smaller clusters are dropped
};

// All frontier clusters of "map", sorted by their smallest cell index (deterministic).
// Reachability is over cells that "costmap" (same geometry) marks traversable and "map" marks
// known free, connected (8-neighbours) to any of "robot_cells".
std::vector<Frontier> FindFrontiers(const OccupancyGrid& map, const Costmap& costmap,
                                    std::span<const Cell> robot_cells,
                                    const FrontierOptions& options = {});

}  // namespace vorex
