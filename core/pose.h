#pragma once
// Planar value types in the REP-103 convention: x forward, y left, angles counter-clockwise in
// radians, all lengths in metres.

#include <cmath>
#include <numbers>

namespace vorex {

// A point in a world frame ("map" unless stated otherwise) [m].
struct Point2 {
  double x = 0.0;  // [m]
  double y = 0.0;  // [m]

  friend bool operator==(const Point2&, const Point2&) = default;
};

inline Point2 operator+(Point2 a, Point2 b) { return {a.x + b.x, a.y + b.y}; }
inline Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
inline Point2 operator*(double s, Point2 p) { return {s * p.x, s * p.y}; }
inline double Dot(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
inline double Norm(Point2 p) { return std::hypot(p.x, p.y); }
inline double Distance(Point2 a, Point2 b) { return Norm(a - b); }

// Wraps an angle [rad] into [-pi, pi).
inline double NormalizeAngle(double angle) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double a = std::fmod(angle + std::numbers::pi, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a - std::numbers::pi;
}

// A planar pose: position [m] and heading "yaw" [rad], counter-clockwise from the x axis.
struct Pose2 {
  double x = 0.0;    // [m]
  double y = 0.0;    // [m]
  double yaw = 0.0;  // [rad], in [-pi, pi)

  Point2 position() const { return {x, y}; }
  friend bool operator==(const Pose2&, const Pose2&) = default;
};

// Rigid transforms of the plane as poses: "t" maps a point of its child frame into its parent
// frame (a Pose2 "map -> odom" takes odom coordinates to map coordinates).
inline Point2 Apply(const Pose2& t, Point2 p) {
  const double c = std::cos(t.yaw), s = std::sin(t.yaw);
  return {t.x + c * p.x - s * p.y, t.y + s * p.x + c * p.y};
}
// "a" after "b": Apply(Compose(a, b), p) == Apply(a, Apply(b, p)).
inline Pose2 Compose(const Pose2& a, const Pose2& b) {
  const Point2 p = Apply(a, b.position());
  return {p.x, p.y, NormalizeAngle(a.yaw + b.yaw)};
}
inline Pose2 Inverse(const Pose2& t) {
  const double c = std::cos(t.yaw), s = std::sin(t.yaw);
  return {-(c * t.x + s * t.y), s * t.x - c * t.y, NormalizeAngle(-t.yaw)};
}

// A velocity command in the robot's base_link frame, as geometry_msgs/Twist for a
// differential drive: forward speed and turn rate.
struct VelocityCommand {
  double linear = 0.0;   // [m/s], along base_link x
  double angular = 0.0;  // [rad/s], about base_link z, counter-clockwise positive
};

}  // namespace vorex
