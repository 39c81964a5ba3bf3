#pragma once
// The paper's metrics (section 2.2): coverage C(t) is the explored share of the explorable
// free area; overlap is the share of the explored area that more than one robot has seen.

#include <cstdint>
#include <span>
#include <vector>

#include "core/log_odds_map.h"
#include "core/occupancy_grid.h"

namespace vorex {

// The known share of a map as the server sees it, the stored step metric `coverage`
// (storage/SCHEMA.md): known cells / all cells of the map's grid (at least 1), in [0, 1]. Read
// from the map's incremental count, never from a copy of the grid.
double KnownShare(const LogOddsMap& map);
// The same share of a map's nav_msgs grid (its cells other than kUnknown), for callers that hold
// the grid rather than the log-odds map (the live view's /vorex/metrics).
double KnownShare(const OccupancyGrid& map);
// [m^2] The known free area of a map, the stored step metric `explored_m2`: the cells whose
// value is kFree (0) times resolution^2.
double ExploredFreeArea(const LogOddsMap& map);

// The explorable area: the free cells of the ground truth that are 4-connected through free
// cells to a robot's start position. Only the simulator and the evaluation see it.
class ExplorableArea {
 public:
  ExplorableArea() = default;
  // "truth" is the ground-truth map; "starts" [m] the robots' start positions (a start outside
  // the map or not on free space contributes nothing).
  ExplorableArea(const OccupancyGrid& truth, std::span<const Point2> starts);

  const GridGeometry& geometry() const { return geometry_; }
  bool Contains(Cell c) const { return mask_[geometry_.IndexOf(c)] != 0; }
  int64_t cell_count() const { return count_; }

  // [m^2]: cell_count() cells of resolution^2 each.
  double area_m2() const;

  // Share in [0, 1] of the explorable cells that "map" knows (value >= 0, i.e. not -1). "map"
  // must have this area's geometry. 0 when the area is empty.
  double CoverageOf(const OccupancyGrid& map) const;
  // Share in [0, 1] of the explored explorable cells (known in any of "robot_maps") that are
  // known in two or more of them. 0 when nothing is explored. Every map must be non-null and
  // have this area's geometry.
  double OverlapOf(std::span<const OccupancyGrid* const> robot_maps) const;

 private:
  GridGeometry geometry_;
  std::vector<uint8_t> mask_;
  int64_t count_ = 0;
};

}  // namespace vorex
