#pragma once
// The observation o_i of one robot for the learned policies (paper, section 3.2.1): its LiDAR
// ranges subsampled and normalised, the relative positions of the nearest other robots, and its
// own heading, as one fixed-length vector of floats.

#include <span>
#include <vector>

#include "policy/strategy.h"

namespace vorex {

struct ObservationConfig {
  // Ranges kept from the scan, uniformly subsampled: 120 of the 720 beams (every 6th).
  int lidar_samples = 120;
  // The K nearest other robots enter the observation; absent ones are padded. 3 covers the
  // paper's fleets (2 and 3 robots, so up to 2 others) with room for one more, and keeps the
  // input size fixed for larger fleets, where the nearest robots are the ones whose cells and
  // targets interact with this robot's most.
  int max_other_robots = 3;
  // [m] Ranges are divided by this and clamped to [0, 1]; the paper's LiDAR reaches 5 m.
  double range_max = 5.0;
  // [m] Distances to other robots are divided by this and clamped to [0, 1]; about the size of
  // the built-in worlds' rooms, beyond which a robot's exact distance matters little.
  double robot_distance_scale = 10.0;
};

// The length of every observation made with "config":
// lidar_samples + 3 * max_other_robots + 2.
int ObservationSize(const ObservationConfig& config);

// The observation of "self", laid out as:
// - [0, lidar_samples): ranges of beams floor(i * n / lidar_samples) for n beams in the scan
//   (beams 0, 6, 12, ... of 720), each r / range_max clamped to [0, 1]. A missing or empty scan
//   and a non-finite reading count as max range (1).
// - then, for the K = max_other_robots nearest robots of "others" (by Euclidean distance, ties
//   by ascending id; robots with self's id or a non-finite pose are skipped), nearest first,
//   three values each: the distance / robot_distance_scale clamped to [0, 1], then sin and cos of
//   the bearing beta (the direction to the robot relative to self's heading, counter-clockwise
//   positive as REP-103: a robot to the left has sin(beta) > 0). Sin and cos rather than beta
//   itself, so that the input is continuous where beta wraps from pi to -pi (a robot straight
//   behind would otherwise flip between the two extremes). Missing robots are (1, 0, 0): as far
//   as the scale, and a direction no real robot has (sin^2 + cos^2 = 0).
// - last, sin and cos of self's heading (yaw), for the same reason.
// Size ObservationSize(config); deterministic for equal input.
std::vector<float> MakeObservation(const RobotView& self, std::span<const RobotView> others,
                                   const ObservationConfig& config);

}  // namespace vorex
