#pragma once
// A path follower for a differential drive: pure pursuit on a polyline of world points with
// velocity and acceleration limits, rotate-in-place for large heading errors, and a stopping
// profile that brings the robot to rest at the path's end.

#include <cstddef>
#include <limits>
#include <numbers>
#include <vector>

#include "core/pose.h"
#include "core/robot_spec.h"

namespace vorex {

struct PathFollowerParams {
  double lookahead_distance = 0.6;  // [m] along the path, ahead of the robot's projection on it
  // Above this heading error to the lookahead point the robot stops translating and turns in
  // place [rad].
  double rotate_in_place_angle = std::numbers::pi / 3.0;
  // How far beyond the current path segment the projection search looks, so that a path that
  // passes near itself is not short-cut [m].
  double projection_window = 1.5;
  // Speed regulation on curves: the path's turn is measured between chords of this length on
  // either side of points sampled every "curvature_sample_step" [m] up to the braking distance
  // ahead; the speed on a curve of radius r is at most sqrt(max_lateral_accel * r) and
  // max_angular_speed * r, and the robot brakes in time (at max_linear_accel) to reach it.
  double curvature_chord = 0.3;        // [m]
  double curvature_sample_step = 0.1;  // [m]
  double max_lateral_accel = 0.5;      // [m/s^2]
};

// Follows one path at a time. Deterministic: the same sequence of calls gives the same
// commands. Holds only the path and the robot's progress along it (the projection never moves
// backwards), no time and no simulator.
class PathFollower {
 public:
  explicit PathFollower(RobotSpec spec, PathFollowerParams params = {});

  // Replaces the path [m] (map frame, in driving order) and resets the progress to its start.
  // An empty path makes ComputeCommand() brake to a halt.
  void SetPath(std::vector<Point2> path);
  const std::vector<Point2>& path() const { return path_; }

  // The command for the robot at "pose", given the command sent on the previous tick
  // "previous" and the tick length "dt" [s] > 0. The result satisfies |linear| <=
  // max_linear_speed, |angular| <= max_angular_speed, and differs from "previous" by at most
  // max_linear_accel * dt and max_angular_accel * dt. The linear speed never exceeds
  // sqrt(2 * max_linear_accel * d), d [m] the remaining path length, so the robot can stop at
  // the end, nor the speed from which it can stop within "clear_distance" [m] (the free
  // distance straight ahead, from a map; infinity when unknown). When that clearance stops
  // the robot short of the path it turns in place towards the path instead. The linear command
  // is never negative (no reversing) when "previous.linear" is not.
  VelocityCommand ComputeCommand(const Pose2& pose, const VelocityCommand& previous, double dt,
                                 double clear_distance = std::numeric_limits<double>::infinity());

  // Path length [m] from the robot's last projection on the path to its end (0 for an empty
  // path); updated by ComputeCommand().
  double RemainingLength() const;
  // Index of the path segment [i, i+1] the robot last projected onto.
  size_t progress_segment() const { return segment_; }
  // The point on the path "distance" [m] ahead of the last projection, clamped to the end.
  Point2 PointAhead(double distance) const;

 private:
  // Arc length [m] from the path's start to the last projection.
  double ProgressLength() const;
  // The point at arc length "s" [m], clamped to the path.
  Point2 PointAt(double s) const;
  // The highest speed [m/s] from which the robot can slow down for every curve ahead.
  double CurveSpeedLimit(double dt) const;
  // Updates segment_ and t_ to the closest point of the path to "p" within the window.
  void Project(Point2 p);

  RobotSpec spec_;
  PathFollowerParams params_;
  std::vector<Point2> path_;
  std::vector<double> cumulative_;  // [m], path length from the start to each vertex
  size_t segment_ = 0;              // the segment [segment_, segment_ + 1] projected onto
  double t_ = 0.0;                  // [0, 1], position of the projection on that segment
};

}  // namespace vorex
