#pragma once
// The decision service as a robot sees it: register, report what you see, ask for goals, say
// how they ended. One interface, several implementations: the in-process coordinator
// (server/coordinator.h), and the TCP and DDS connections to vorexd. Every caller is tested
// against the same contract.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/decision_record.h"
#include "core/goal_status.h"
#include "core/laser_scan.h"
#include "core/odom_alignment.h"
#include "core/pose.h"
#include "core/robot_id.h"
#include "core/robot_spec.h"

namespace vorex {

struct RobotHello {
  std::string name;  // unique in the fleet, e.g. "robot0"; also its ROS namespace
  RobotSpec spec;
  // In the shared "map" frame. nullopt: unknown (protocol version 2's odom robot): the robot
  // reports every pose in its own "<name>/odom" frame, and the service aligns that frame with
  // "map" itself (alignment()); the first robot without one defines "map".
  std::optional<Pose2> start_pose{};
};

struct GoalReply {
  RobotId robot;
  // The robot's n-th answer is step n, with a target or without (proto/README.md). The
  // episode's step count T counts only answers with a target (sim/episode_runner.cc).
  int step = 0;
  // The target [m] in "frame"; nullopt when the server has nothing left for it.
  std::optional<Point2> target;
  // Why there is no target (core/decision_record.h); kNone when there is one.
  NoTargetReason no_target = NoTargetReason::kNone;
  // kMap, except for an odom robot not aligned yet (kOdom: its own "<name>/odom").
  GoalFrame frame = GoalFrame::kMap;
  // For an odom robot: the target in its odom frame (the service's estimate of map -> odom
  // when it decided); nullopt for a robot with a start pose.
  std::optional<Point2> odom_target{};
};

class DecisionService {
 public:
  virtual ~DecisionService() = default;

  // Admits a robot; returns its id (ids are assigned 0, 1, 2... in order of arrival).
  virtual RobotId Register(const RobotHello& hello) = 0;
  // A scan taken at "stamp_s" [s] with the LiDAR at "pose" (map frame; an odom robot's own
  // odom frame).
  virtual void Observe(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) = 0;
  // One decision for each of "robots" (each then has that goal), made together so that they
  // are coordinated. Order of the replies follows "robots".
  virtual std::vector<GoalReply> RequestGoals(std::span<const RobotId> robots, double stamp_s) = 0;
  // How the robot's current goal ended.
  virtual void ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) = 0;
  // The robot leaves the fleet; the others' decisions no longer consider it.
  virtual void Leave(RobotId robot) = 0;
  // The service's latest estimate of map -> <robot>/odom for an odom robot (RobotHello without
  // start pose); aligned false for one not aligned and for a robot with a start pose.
  virtual OdomAlignment alignment(RobotId /*robot*/) const { return {}; }
};

}  // namespace vorex
