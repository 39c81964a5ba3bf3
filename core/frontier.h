#pragma once
// Frontier detection (Yamauchi 1997): a frontier cell is an unknown cell with a free
// 4-neighbour; frontiers are clusters of frontier cells by 8-connectivity.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/costmap.h"
#include "core/occupancy_grid.h"

namespace vorex {

struct Frontier {
  std::vector<Cell> cells;  // the frontier cells of this cluster
  Point2 centroid;          // [m], mean of the cells' centres
  // A goal cell for this frontier: a reachable cell (see FrontierGoalChooser) chosen as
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

// Frontier clustering: all frontier clusters of "map" with at least "min_cluster_size" cells,
// sorted by their smallest cell index, each cluster's cells sorted by index (deterministic), each
// with its centroid; "nearest_reachable" is left empty (FrontierGoalChooser fills it). O(cells).
std::vector<Frontier> ClusterFrontiers(const OccupancyGrid& map,
                                       const FrontierOptions& options = {});

// Goal-cell choice for the frontiers of one map (Frontier::nearest_reachable). A cell is
// reachable when "costmap" (same geometry as "map") marks it traversable without unknown, "map"
// marks it known free, and it is connected through such cells to one of "robot_cells" by the
// moves PlanPath makes (8-neighbours without cutting corners, which gives the same components
// as 4-neighbours). A robot cell in the grid seeds that fill whatever its value (robots sit near
// walls, in inscribed cells) but is only a reachable cell itself when it passes the test above.
// Robot cells outside the grid are ignored. The reachable cells are found once, by Reset; the
// components of free space that rule 2 needs are labelled the first time a frontier needs them.
// Its buffers are kept across Reset calls, so one chooser reused costs no fresh memory.
class FrontierGoalChooser {
 public:
  FrontierGoalChooser() = default;
  FrontierGoalChooser(const OccupancyGrid& map, const Costmap& costmap,
                      std::span<const Cell> robot_cells) {
    Reset(map, costmap, robot_cells);
  }
  // Starts over for "map", "costmap" and "robot_cells" (see above). "map" and "costmap" must
  // stay alive and unchanged until the next Reset while GoalOf is called.
  void Reset(const OccupancyGrid& map, const Costmap& costmap, std::span<const Cell> robot_cells);

  // Whether "c" is a reachable cell; false outside the grid or before the first Reset.
  bool IsReachable(Cell c) const;
  // The goal cell of "frontier", a cluster of this map's frontier cells (as ClusterFrontiers
  // returns them): rules 1 to 3 of Frontier::nearest_reachable. nullopt before the first Reset.
  std::optional<Cell> GoalOf(const Frontier& frontier);

 private:
  bool IsGoal(int64_t index) const;
  int64_t NearestTouching(const Frontier& frontier) const;   // rule 1; -1 when none
  int64_t NearestInBorderedSpace(const Frontier& frontier);  // rule 2; -1 when none
  void LabelComponents();

  const OccupancyGrid* map_ = nullptr;
  const Costmap* costmap_ = nullptr;
  std::vector<uint8_t> reachable_;           // 1 where connected to a robot cell
  std::vector<int32_t> component_;           // free-space component of each cell, -1 if none
  std::vector<uint8_t> component_has_goal_;  // by component: holds a reachable cell
  bool components_labelled_ = false;
  std::vector<int32_t> queue_;
};

// The frontiers of "map", each with its goal cell: ClusterFrontiers, then
// FrontierGoalChooser(map, "costmap", "robot_cells").GoalOf for each cluster. O(cells) for a map
// of ~160k cells (a few ms).
std::vector<Frontier> FindFrontiers(const OccupancyGrid& map, const Costmap& costmap,
                                    std::span<const Cell> robot_cells,
                                    const FrontierOptions& options = {});

}  // namespace vorex
