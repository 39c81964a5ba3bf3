#pragma once
// A differential-drive body with speed and acceleration limits that never passes through walls
// or other robots.

#include <span>

#include "core/pose.h"
#include "core/robot_spec.h"
#include "sim/world.h"

namespace vorex {

struct StepResult {
  bool collided = false;  // the motion was cut short by a wall or another robot
  double distance = 0.0;  // [m], path length travelled during the step (>= 0)
};

class DiffDriveBody {
 public:
  // A body at rest at "pose".
  DiffDriveBody(const RobotSpec& spec, const Pose2& pose);

  const RobotSpec& spec() const { return spec_; }
  const Pose2& pose() const { return pose_; }
  double linear_velocity() const { return linear_; }    // [m/s]
  double angular_velocity() const { return angular_; }  // [rad/s]
  double odometer() const { return odometer_; }         // [m], total path length
  Disc footprint() const { return {pose_.position(), spec_.radius}; }

  // Moves the body to "pose" at rest (a reset, not a motion: the odometer is kept).
  void Teleport(const Pose2& pose);

  // Advances by "dt" [s] >= 0. The command is clamped to the spec's top speeds, then the
  // velocities move towards it by at most max_linear_accel * dt and max_angular_accel * dt, and
  // the pose follows the unicycle model exactly (a circular arc, or a segment when the turn
  // rate is 0) at those velocities. When the disc would meet a wall (World::IsFreeDisc) or
  // overlap a disc of "others" (which must not include this body), it stops at the last
  // collision-free point of the arc (within 0.1 mm), its linear velocity becomes 0 and the
  // result says "collided". Turning in place is always possible. A body that already starts
  // in collision only accepts motions that do not bring it deeper into it.
  StepResult Step(VelocityCommand cmd, double dt, const World& world, std::span<const Disc> others);

 private:
  RobotSpec spec_;
  Pose2 pose_;
  double linear_ = 0.0;    // [m/s]
  double angular_ = 0.0;   // [rad/s]
  double odometer_ = 0.0;  // [m]
};

// The pose reached from "start" after "dt" [s] at constant "linear" [m/s] and "angular"
// [rad/s] (the exact unicycle arc); the yaw is normalised to [-pi, pi).
Pose2 IntegrateArc(const Pose2& start, double linear, double angular, double dt);

}  // namespace vorex
