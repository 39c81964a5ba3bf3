#pragma once
// The observation o_i of one robot for the learned policies (paper, section 3.2.1): its LiDAR
// ranges subsampled and normalised, the relative positions of the nearest other robots, and its
// own heading, as one fixed-length vector of floats.

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "policy/strategy.h"

namespace vorex {

struct ObservationConfig {
  // Directions the scan is read in, evenly spaced over the full circle: 120 (every 3 degrees,
  // every 6th beam of the paper's 720).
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

// The direction [rad] of LiDAR sample "j" of "samples" in the robot's base frame (the sensor
// frame is taken as the base frame, as TransformAction does): -pi + j * 2 pi / samples, so
// sample 0 looks straight behind and sample samples / 2 straight ahead. These are the
// directions of beams 0, 6, 12, ... of the simulator's 720-beam scan (angle_min -pi), which the
// shipped checkpoints were trained on.
double ObservationSampleAngle(int j, int samples);

// The index of the beam of "scan" whose direction (LaserScan::AngleOf, compared modulo 2 pi) is
// nearest "angle" [rad, sensor frame]; nullopt when the scan has no
// beams, a zero or non-finite increment, or no beam within half an increment of "angle" (a
// direction outside a LiDAR's field of view). A negative increment (a clockwise scan) works too.
std::optional<size_t> BeamToward(const LaserScan& scan, double angle);

// The observation of "self", laid out as:
// - [0, lidar_samples): the scan read by direction, not by beam index, so the same physical
//   scan gives the same observation however the LiDAR numbers its beams (angle_min 0 or -pi,
//   clockwise or counter-clockwise, 360 or 720 beams): sample j is the reading of
//   BeamToward(scan, ObservationSampleAngle(j, lidar_samples)), the nearest beam (a scan denser
//   than the samples is subsampled, a sparser one repeats its beams), as r / range_max clamped
//   to [0, 1]. A missing or empty scan, a direction no beam covers, a NaN and +Inf (REP-117's
//   "no return") count as max range (1); -Inf (REP-117's "too close to measure") counts as 0.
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
