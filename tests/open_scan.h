#pragma once
// A scan of "spec"'s LiDAR that sees nothing: every beam at its maximum range.
// For the process tests whose robots report observations the server integrates as open space.

#include <cstddef>

#include "core/laser_scan.h"
#include "core/robot_spec.h"

namespace vorex::testing {

inline LaserScan OpenScan(const RobotSpec& spec = RobotSpec()) {
  LaserScan scan;
  scan.angle_min = spec.lidar.angle_min;
  scan.angle_increment = spec.lidar.angle_increment();
  scan.range_min = spec.lidar.range_min;
  scan.range_max = spec.lidar.range_max;
  scan.ranges.assign(static_cast<size_t>(spec.lidar.beams),
                     static_cast<float>(spec.lidar.range_max));
  return scan;
}

}  // namespace vorex::testing
