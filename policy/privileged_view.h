#pragma once
// What training may know that a served strategy never does: the ground truth, asked about
// through the merged map. The training environment (cli/, which owns the simulated world)
// implements it; the reward and the critics of the learned strategies use it, their actors
// never do.

#include "core/occupancy_grid.h"
#include "core/pose.h"

namespace vorex {

class PrivilegedView {
 public:
  virtual ~PrivilegedView() = default;
  // The share in [0, 1] of the explorable free area that "map" knows: the coverage the
  // evaluation reports (core/coverage.h). "map" has the world's geometry.
  virtual double Coverage(const OccupancyGrid& map) const = 0;
  // The explorable area [m^2] still unknown in "map" that a LiDAR of "range" [m] at "from" [m]
  // would really see (rays cast on the ground truth).
  virtual double TrueGain(const OccupancyGrid& map, Point2 from, double range) const = 0;
};

}  // namespace vorex
