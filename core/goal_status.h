#pragma once
// How a navigation goal ended, as the robot-side stack reports it.

#include <string_view>

namespace vorex {

enum class GoalStatus {
  kActive,       // still driving
  kReached,      // within tolerance of the target
  kUnreachable,  // no path to the target on the robot's own costmap when it was given
  kBlocked,      // the path became blocked and no new path was found, or the robot is stuck
  kTimedOut,     // the goal's time budget ran out
};

inline std::string_view ToString(GoalStatus s) {
  switch (s) {
    case GoalStatus::kActive:
      return "active";
    case GoalStatus::kReached:
      return "reached";
    case GoalStatus::kUnreachable:
      return "unreachable";
    case GoalStatus::kBlocked:
      return "blocked";
    case GoalStatus::kTimedOut:
      return "timed_out";
  }
  return "unknown";
}

}  // namespace vorex
