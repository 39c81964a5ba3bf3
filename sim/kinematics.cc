#include "sim/kinematics.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace vorex {
namespace {

// Motion is checked for collisions at least this often along the path [m]; between two checks
// a disc of radius >= 0.05 m can graze a corner by at most ~0.3 mm.
constexpr double kCheckSpacing = 0.005;
// Bisection stops when the free and colliding fractions are this close along the path [m].
constexpr double kContactTolerance = 1e-4;

// sin(u) / u, accurate near 0.
double Sinc(double u) {
  if (std::abs(u) < 1e-4) return 1.0 - u * u / 6.0;
  return std::sin(u) / u;
}

double ClampFinite(double v, double limit) {
  if (!std::isfinite(v)) return 0.0;
  return std::clamp(v, -limit, limit);
}

}  // namespace

Pose2 IntegrateArc(const Pose2& start, double linear, double angular, double dt) {
  // The chord of the arc: length v dt sinc(w dt / 2), direction yaw + w dt / 2. Exact for any
  // turn rate, and stable as it goes to 0.
  const double turn = angular * dt;
  const double chord = linear * dt * Sinc(0.5 * turn);
  const double mid = start.yaw + 0.5 * turn;
  return {start.x + chord * std::cos(mid), start.y + chord * std::sin(mid),
          NormalizeAngle(start.yaw + turn)};
}

DiffDriveBody::DiffDriveBody(const RobotSpec& spec, const Pose2& pose)
    : spec_(spec), pose_{pose.x, pose.y, NormalizeAngle(pose.yaw)} {}

void DiffDriveBody::Teleport(const Pose2& pose) {
  pose_ = {pose.x, pose.y, NormalizeAngle(pose.yaw)};
  linear_ = 0.0;
  angular_ = 0.0;
}

StepResult DiffDriveBody::Step(VelocityCommand cmd, double dt, const World& world,
                               std::span<const Disc> others) {
  assert(dt >= 0.0);
  if (!(dt > 0.0)) return {};
  const double target_v = ClampFinite(cmd.linear, spec_.max_linear_speed);
  const double target_w = ClampFinite(cmd.angular, spec_.max_angular_speed);
  const double max_dv = spec_.max_linear_accel * dt;
  const double max_dw = spec_.max_angular_accel * dt;
  linear_ += std::clamp(target_v - linear_, -max_dv, max_dv);
  angular_ += std::clamp(target_w - angular_, -max_dw, max_dw);

  const double radius = spec_.radius;
  const Pose2 start = pose_;
  const double path = std::abs(linear_) * dt;  // [m], if nothing is in the way
  const auto at = [&](double fraction) {
    return IntegrateArc(start, linear_, angular_, fraction * dt);
  };
  // How far the disc at "p" is from touching anything [m]; negative when it overlaps.
  const auto margin = [&](Point2 p) {
    double m = world.ClearanceAt(p) - radius;
    for (const Disc& d : others) m = std::min(m, Distance(p, d.centre) - radius - d.radius);
    return m;
  };
  const auto is_free = [&](Point2 p) {
    if (!world.IsFreeDisc(p, radius)) return false;
    return std::all_of(others.begin(), others.end(),
                       [&](const Disc& d) { return Distance(p, d.centre) >= radius + d.radius; });
  };
  // Stops after "fraction" of the motion and turns in place for the rest of the step.
  const auto stop_at = [&](double fraction) {
    const Pose2 contact = at(fraction);
    pose_ = {contact.x, contact.y, NormalizeAngle(contact.yaw + angular_ * (1.0 - fraction) * dt)};
    const double travelled = path * fraction;
    linear_ = 0.0;
    odometer_ += travelled;
    return StepResult{true, travelled};
  };

  if (path == 0.0) {
    pose_ = at(1.0);
    return {};
  }
  if (!is_free(start.position())) {
    // Already in contact or overlapping: only motions that do not go deeper are allowed.
    if (margin(at(1.0).position()) >= margin(start.position())) {
      pose_ = at(1.0);
      odometer_ += path;
      return {false, path};
    }
    return stop_at(0.0);
  }
  const int checks = std::max(1, static_cast<int>(std::ceil(path / kCheckSpacing)));
  double free_fraction = 0.0;
  for (int k = 1; k <= checks; ++k) {
    const double fraction = static_cast<double>(k) / checks;
    if (is_free(at(fraction).position())) {
      free_fraction = fraction;
      continue;
    }
    double lo = free_fraction, hi = fraction;
    while ((hi - lo) * path > kContactTolerance) {
      const double mid = 0.5 * (lo + hi);
      (is_free(at(mid).position()) ? lo : hi) = mid;
    }
    return stop_at(lo);
  }
  pose_ = at(1.0);
  odometer_ += path;
  return {false, path};
}

}  // namespace vorex
