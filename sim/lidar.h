#pragma once
// The simulated 2D LiDAR: exact grid ray casting against the ground truth plus analytic hits on
// the other robots' discs, with optional seeded Gaussian range noise.

#include <random>
#include <span>
#include <vector>

#include "core/laser_scan.h"
#include "core/pose.h"
#include "core/robot_spec.h"
#include "sim/world.h"

namespace vorex {

// A LiDAR of one LidarSpec, with the beam directions precomputed. Reuse one per spec: this is
// the simulator's hot path.
class ScanSimulator {
 public:
  explicit ScanSimulator(const LidarSpec& spec);

  const LidarSpec& spec() const { return spec_; }

  // One scan from "sensor_pose" (map frame). Beam i points at sensor_pose.yaw + spec.angle_min +
  // i * spec.angle_increment(). A beam stops at the first obstacle cell of the truth (the edge of
  // the grid is opaque too) or at the nearest disc of "other_robots"; a disc that contains the
  // sensor is ignored, so the caller may pass the whole fleet. A beam that hits nothing within
  // range_max reads exactly range_max. With range_noise_stddev > 0 every other beam gets
  // Gaussian noise drawn from "rng" and is clamped to [range_min, range_max).
  LaserScan Simulate(const World& world, const Pose2& sensor_pose,
                     std::span<const Disc> other_robots, std::mt19937_64& rng) const;

 private:
  LidarSpec spec_;
  std::vector<double> cos_;  // of the beam angles in the sensor frame
  std::vector<double> sin_;
  float max_range_reading_;  // the smallest float >= range_max
  float max_noisy_reading_;  // the largest float < range_max
};

// The same as ScanSimulator(spec).Simulate(...), with the beam table cached per thread and
// rebuilt only when "spec" changes.
LaserScan SimulateScan(const World& world, const Pose2& sensor_pose, const LidarSpec& spec,
                       std::span<const Disc> other_robots, std::mt19937_64& rng);

}  // namespace vorex
