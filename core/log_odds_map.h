#pragma once
// A log-odds occupancy map that integrates LiDAR scans along exact grid rays.

#include <utility>
#include <vector>

#include "core/laser_scan.h"
#include "core/occupancy_grid.h"
#include "core/pose.h"

namespace vorex {

struct LogOddsParams {
  float hit = 0.85f;        // log-odds added to the cell a beam ends in (p ~ 0.7)
  float miss = -0.4f;       // log-odds added to each cell a beam passes through (p ~ 0.4)
  float clamp_min = -2.0f;  // lower bound of a cell's log-odds
  float clamp_max = 3.5f;   // upper bound of a cell's log-odds
};

class LogOddsMap {
 public:
  LogOddsMap() = default;
  explicit LogOddsMap(GridGeometry geometry, LogOddsParams params = {});

  // A map of "geometry" holding exactly these cells (what log_odds() and observed() of a map
  // gave: one value each per cell, row-major; observed 0 or 1): a checkpoint read back.
  // Throws std::invalid_argument when a size does not match the geometry, a log-odds value is
  // not finite, or an observed flag is neither 0 nor 1.
  static LogOddsMap FromCells(GridGeometry geometry, LogOddsParams params,
                              std::vector<float> log_odds, std::vector<uint8_t> observed);
  const GridGeometry& geometry() const { return geometry_; }
  const LogOddsParams& params() const { return params_; }
  const std::vector<float>& log_odds() const { return log_odds_; }
  const std::vector<uint8_t>& observed() const { return observed_; }

  // Integrates one scan taken at "sensor_pose" (the LiDAR's pose in this map's frame). Each
  // valid beam clears the cells it passes through and marks the cell it ends in as hit;
  // a hit on a cell boundary marks the cell behind the boundary (the obstacle's side);
  // a beam at max range (or beyond) clears up to range_max and marks nothing. Invalid beams
  // (NaN, below range_min) are skipped. Parts of beams outside the grid are ignored.
  void Integrate(const Pose2& sensor_pose, const LaserScan& scan);

  // True once any beam has touched the cell.
  bool IsKnown(Cell c) const { return observed_[geometry_.IndexOf(c)] != 0; }
  float LogOddsAt(Cell c) const { return log_odds_[geometry_.IndexOf(c)]; }
  // The nav_msgs value of a cell: -1 never observed, else round(100 * p(occupied)) mapped to
  // 0 (free) when p < 0.35, 100 (occupied) when p > 0.65, the percentage in between.
  int8_t ValueAt(Cell c) const;
  OccupancyGrid ToOccupancyGrid() const;
  // Rewrites the cells of "grid" (this map's geometry) inside "box" from this map, in place:
  // after it, "grid" equals ToOccupancyGrid() wherever the two differed only inside "box".
  void RefreshOccupancyGrid(OccupancyGrid& grid, CellBox box) const;
  int64_t CountKnown() const { return known_count_; }
  // The cells whose ValueAt is kFree (0), kept exactly as Integrate changes cells: equals the
  // number of kFree cells of ToOccupancyGrid() at any time, without copying the map.
  int64_t CountFree() const { return free_count_; }

  // The smallest box holding every cell whose ValueAt changed (or that became known) since the
  // last call, then empty again: what a grid copy and a costmap must refresh, often much less
  // than the scans' reach.
  CellBox TakeChangedBox() { return std::exchange(changed_box_, {}); }

  // When enabled, every cell that becomes known is recorded (row-major index) until taken, so
  // a caller can keep metrics incrementally instead of rescanning the grid.
  void set_track_newly_known(bool on) { track_newly_known_ = on; }
  std::vector<int64_t> TakeNewlyKnown() { return std::exchange(newly_known_, {}); }

 private:
  GridGeometry geometry_;
  LogOddsParams params_;
  std::vector<float> log_odds_;
  std::vector<uint8_t> observed_;
  int64_t known_count_ = 0;
  int64_t free_count_ = 0;
  CellBox changed_box_;
  bool track_newly_known_ = false;
  std::vector<int64_t> newly_known_;
};

}  // namespace vorex
