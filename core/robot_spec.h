#pragma once
// The physical description of a robot, shared by the simulator, the robot-side stack and the
// decision server. Defaults are the paper's TurtleBot3 set-up (section 4.1).

#include <numbers>

namespace vorex {

struct LidarSpec {
  int beams = 720;                       // over the full circle
  double angle_min = -std::numbers::pi;  // [rad], first beam, base_link frame
  double range_min = 0.12;               // [m]
  double range_max = 5.0;                // [m]
  double range_noise_stddev = 0.0;       // [m], Gaussian, added to each range
  double angle_increment() const { return 2.0 * std::numbers::pi / beams; }  // [rad]
};

struct RobotSpec {
  double radius = 0.105;           // [m], disc footprint (TurtleBot3 burger)
  double max_linear_speed = 1.0;   // [m/s]
  double max_linear_accel = 0.3;   // [m/s^2]
  double max_angular_speed = 2.0;  // [rad/s]
  double max_angular_accel = 3.0;  // [rad/s^2]
  LidarSpec lidar;
};

}  // namespace vorex
