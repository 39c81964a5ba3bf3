#pragma once
// A planar LiDAR scan with sensor_msgs/LaserScan semantics.

#include <cstddef>
#include <vector>

namespace vorex {

struct LaserScan {
  double angle_min = 0.0;        // [rad], angle of the first beam in the sensor frame
  double angle_increment = 0.0;  // [rad], counter-clockwise step between beams
  double range_min = 0.0;        // [m], readings below are invalid
  double range_max = 0.0;        // [m], a beam that hits nothing reports range_max
  std::vector<float> ranges;     // [m], one per beam

  double AngleOf(size_t beam) const {
    return angle_min + static_cast<double>(beam) * angle_increment;
  }
  // A reading that a map may integrate: finite and within [range_min, range_max].
  bool IsValid(size_t beam) const {
    const float r = ranges[beam];
    return r == r && r >= range_min && r <= range_max;
  }
  // True when the beam hit nothing within range (it reads range_max or more).
  bool IsMaxRange(size_t beam) const { return ranges[beam] >= range_max; }
};

}  // namespace vorex
