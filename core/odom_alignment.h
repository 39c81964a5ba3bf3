#pragma once
// Robots whose start pose nobody knows (issue 14): such a robot ("odom robot") reports its
// poses in its own "<robot>/odom" frame (REP-105), and the decision server estimates where that
// frame lies in the shared "map" frame by registering the robot's own map against the merged
// map (core/map_registration.h). These are the types the layers share for it.

#include "core/pose.h"

namespace vorex {

// The frame a goal's target is in: the shared "map", or the robot's own "<robot>/odom" (an odom
// robot not aligned yet, whose goals are chosen on its own map).
enum class GoalFrame { kMap, kOdom };

// "map" or "odom", as storage/SCHEMA.md stores it.
constexpr const char* ToString(GoalFrame frame) {
  return frame == GoalFrame::kOdom ? "odom" : "map";
}

// The server's estimate of map -> <robot>/odom.
struct OdomAlignment {
  bool aligned = false;    // false: no estimate (yet, or any more: a merge undone)
  Pose2 map_from_odom;     // Apply(map_from_odom, p_odom) = p_map; identity when not aligned
  double score = 0.0;      // [0, 1] the registration's mean match (1 for the robot defining map)
  double agreement = 0.0;  // [0, 1] of the cells known in both maps that agree
  int revision = 0;        // 0: never aligned; one more with every change
  double stamp_s = 0.0;    // [s] the robot's stamp of the observation the estimate is from
};

}  // namespace vorex
