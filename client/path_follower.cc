#include "client/path_follower.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

namespace vorex {
namespace {

// The largest speed from which braking at "accel" in steps of "accel * dt" (the command is
// held for "dt") comes to rest within "distance": the solution of
// v^2 / (2 a) + v dt / 2 = d, which is below sqrt(2 a d).
double StoppingSpeed(double distance, double accel, double dt) {
  if (distance <= 0.0) return 0.0;
  const double half_step = 0.5 * accel * dt;
  return std::sqrt(half_step * half_step + 2.0 * accel * distance) - half_step;
}

double Ramp(double desired, double previous, double max_step, double limit) {
  const double ramped = std::clamp(desired, previous - max_step, previous + max_step);
  return std::clamp(ramped, -limit, limit);
}

}  // namespace

PathFollower::PathFollower(RobotSpec spec, PathFollowerParams params)
    : spec_(spec), params_(params) {}

void PathFollower::SetPath(std::vector<Point2> path) {
  path_ = std::move(path);
  cumulative_.assign(path_.size(), 0.0);
  for (size_t i = 1; i < path_.size(); ++i) {
    cumulative_[i] = cumulative_[i - 1] + Distance(path_[i - 1], path_[i]);
  }
  segment_ = 0;
  t_ = 0.0;
}

double PathFollower::RemainingLength() const {
  if (path_.size() < 2) return 0.0;
  return cumulative_.back() - ProgressLength();
}

double PathFollower::ProgressLength() const {
  if (path_.size() < 2) return 0.0;
  return cumulative_[segment_] + t_ * (cumulative_[segment_ + 1] - cumulative_[segment_]);
}

Point2 PathFollower::PointAt(double s) const {
  if (path_.empty()) return {};
  if (s <= 0.0) return path_.front();
  if (s >= cumulative_.back()) return path_.back();
  // The first vertex beyond s; the point lies on the segment ending there.
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const size_t j = static_cast<size_t>(it - cumulative_.begin());
  const double len = cumulative_[j] - cumulative_[j - 1];
  const double u = len > 0.0 ? (s - cumulative_[j - 1]) / len : 1.0;
  return path_[j - 1] + u * (path_[j] - path_[j - 1]);
}

Point2 PathFollower::PointAhead(double distance) const {
  return PointAt(ProgressLength() + std::max(distance, 0.0));
}

double PathFollower::CurveSpeedLimit(double dt) const {
  const double a = spec_.max_linear_accel;
  const double v_max = spec_.max_linear_speed;
  const double c = params_.curvature_chord;
  const double s0 = ProgressLength();
  const double horizon = v_max * v_max / (2.0 * a) + params_.lookahead_distance;
  const double end = std::min(cumulative_.back(), s0 + horizon);
  double limit = v_max;
  for (double s = s0; s < end; s += params_.curvature_sample_step) {
    const Point2 p = PointAt(s);
    const Point2 in = p - PointAt(s - c);
    const Point2 out = PointAt(s + c) - p;
    const double n_in = Norm(in), n_out = Norm(out);
    if (n_in < 1e-6 || n_out < 1e-6) continue;
    const double cross = in.x * out.y - in.y * out.x;
    const double turn = std::abs(std::atan2(cross, Dot(in, out)));  // [rad]
    if (turn < 1e-3) continue;
    // The circle through the two chords, a lower bound of the radius pursuit will drive.
    const double radius = 0.5 * std::min(n_in, n_out) / std::sin(0.5 * turn);
    const double v_curve =
        std::min(spec_.max_angular_speed * radius, std::sqrt(params_.max_lateral_accel * radius));
    // The speed from which braking reaches v_curve at s.
    const double v = StoppingSpeed(s - s0 + v_curve * v_curve / (2.0 * a), a, dt);
    limit = std::min(limit, v);
  }
  return limit;
}

void PathFollower::Project(Point2 p) {
  if (path_.size() < 2) return;
  const double seg_len = cumulative_[segment_ + 1] - cumulative_[segment_];
  const double s_now = cumulative_[segment_] + t_ * seg_len;
  double best_d2 = std::numeric_limits<double>::infinity();
  size_t best_seg = segment_;
  double best_t = t_;
  for (size_t j = segment_; j + 1 < path_.size(); ++j) {
    if (j > segment_ && cumulative_[j] > s_now + params_.projection_window) break;
    const Point2 a = path_[j];
    const Point2 ab = path_[j + 1] - a;
    const double len2 = Dot(ab, ab);
    double t = len2 > 0.0 ? std::clamp(Dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    if (j == segment_) t = std::max(t, t_);  // never move backwards
    const Point2 q = a + t * ab;
    const double d2 = Dot(p - q, p - q);
    if (d2 < best_d2) {
      best_d2 = d2;
      best_seg = j;
      best_t = t;
    }
  }
  segment_ = best_seg;
  t_ = best_t;
}

VelocityCommand PathFollower::ComputeCommand(const Pose2& pose, const VelocityCommand& previous,
                                             double dt, double clear_distance) {
  assert(dt > 0.0);
  const double dv = spec_.max_linear_accel * dt;
  const double dw = spec_.max_angular_accel * dt;
  const auto brake = [&] {
    return VelocityCommand{Ramp(0.0, previous.linear, dv, spec_.max_linear_speed),
                           Ramp(0.0, previous.angular, dw, spec_.max_angular_speed)};
  };
  if (path_.empty()) return brake();

  const Point2 position = pose.position();
  Project(position);
  // Distance left to stop in: along the path, or straight to the end when the robot is off
  // the path near it (the straight distance never exceeds the path length on the path).
  const double remaining = std::max(RemainingLength(), Distance(position, path_.back()));
  const Point2 target = PointAhead(params_.lookahead_distance);

  // The lookahead point in base_link.
  const Point2 d = target - position;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double local_x = c * d.x + s * d.y;
  const double local_y = -s * d.x + c * d.y;
  const double dist2 = local_x * local_x + local_y * local_y;
  constexpr double kArrived = 1e-3;  // [m]
  if (remaining < kArrived || dist2 < kArrived * kArrived) return brake();
  const double heading_error = std::atan2(local_y, local_x);

  const double clear_speed = StoppingSpeed(clear_distance, spec_.max_linear_accel, dt);
  // Below this the robot is held by an obstacle ahead [m/s].
  constexpr double kHeldSpeed = 0.05;
  constexpr double kAligned = 0.05;  // [rad]
  const bool held = clear_speed < kHeldSpeed && std::abs(heading_error) > kAligned;
  if (std::abs(heading_error) > params_.rotate_in_place_angle || held) {
    // Turn towards the lookahead point, slowing so as to stop turning when aligned.
    const double turn_speed =
        std::min(spec_.max_angular_speed,
                 StoppingSpeed(std::abs(heading_error), spec_.max_angular_accel, dt));
    // Still rolling: brake straight first, as the clearance ahead was measured along the
    // heading and a tight arc at speed would sweep sideways.
    constexpr double kTurnBelowSpeed = 0.1;  // [m/s]
    const double w_des =
        previous.linear > kTurnBelowSpeed ? 0.0 : std::copysign(turn_speed, heading_error);
    return {Ramp(0.0, previous.linear, dv, spec_.max_linear_speed),
            Ramp(w_des, previous.angular, dw, spec_.max_angular_speed)};
  }

  // Pure pursuit: the arc through the lookahead point tangent to the heading.
  const double curvature = 2.0 * local_y / dist2;  // [1/m]
  double v_des =
      std::min({spec_.max_linear_speed, StoppingSpeed(remaining, spec_.max_linear_accel, dt),
                CurveSpeedLimit(dt)});
  if (std::abs(curvature) * v_des > spec_.max_angular_speed) {
    v_des = spec_.max_angular_speed / std::abs(curvature);
  }
  const double v = Ramp(v_des, previous.linear, dv, spec_.max_linear_speed);
  const double w = Ramp(curvature * v, previous.angular, dw, spec_.max_angular_speed);
  return {v, w};
}

}  // namespace vorex
