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
  // A goal cell for this frontier: a reachable cell (see FindFrontiers) chosen as
  //  1. the one nearest (Euclidean, cell centres) to the centroid among the reachable cells
  //     that are 8-neighbours of the cluster's cells (a goal at the frontier's edge), else
  //  2. the one nearest to the centroid among the reachable cells of the free space the
  //     cluster borders (4-connected known-free cells, ignoring inflation; e.g. the robot can
  //     enter the room but not get up to the frontier because of the inflation), else
  //  3. nullopt: no robot can get into the free space next to this frontier (e.g. it lies
  //     behind a wall). Ties go to the smaller cell index.
  std::optional<Cell> nearest_reachable;
  int size() const { return static_cast<int>(cells.size()); }
};

struct FrontierOptions {
  int min_cluster_size = 3;  // [cells]; smaller clusters are dropped
};

// All frontier clusters of "map" with at least "min_cluster_size" cells, sorted by their
// smallest cell index, each cluster's cells sorted by index (deterministic). A cell is reachable
// when "costmap" (same geometry as "map") marks it traversable without unknown, "map" marks it
// known free, and it is connected through such cells to one of "robot_cells" by the moves
// PlanPath makes (8-neighbours without cutting corners, which gives the same components as
// 4-neighbours). A robot cell in the grid seeds that fill whatever its value (robots sit near
// walls, in inscribed cells) but is only a reachable cell itself when it passes the test above.
// Robot cells outside the grid are ignored. O(cells) for a map of ~160k cells (a few ms).
std::vector<Frontier> FindFrontiers(const OccupancyGrid& map, const Costmap& costmap,
                                    std::span<const Cell> robot_cells,
                                    const FrontierOptions& options = {});

}  // namespace vorex
