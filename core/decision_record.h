#pragma once
// The decision record: what one decision round decided for one robot. A strategy returns one
// per asking robot (policy/strategy.h), the coordinator keeps it (server/coordinator.h), the
// daemon sends it (proto/vorex.proto Goal) and stores it, and `vorex sim --db` stores the same
// record (storage/SCHEMA.md, table decisions). Nobody recomputes a part of it afterwards.

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "core/grid_geometry.h"
#include "core/odom_alignment.h"
#include "core/pose.h"
#include "core/robot_id.h"

namespace vorex {

// Why a record has no target. One documented set, the same names in the database and in the
// protocols (proto/README.md); kNone exactly when there is a target.
enum class NoTargetReason : uint8_t {
  kNone = 0,      // "none": the record has a target
  kDone,          // "done": exploration is done, the merged map reached the target coverage
  kNoFrontier,    // "no_frontier": no reachable frontier is left for this robot
  kOutOfTime,     // "out_of_time": the decision's time budget was spent before this robot
  kPaused,        // "paused": the episode is paused (reserved for the operator API, issue 12)
  kStopped,       // "stopped": the episode was stopped (reserved for the operator API)
  kOutOfService,  // "out_of_service": the robot is out of service (reserved, operator API)
  kReturnedHome,  // "returned_home": the robot is home after a return home (reserved)
};
// The stored and logged name ("no_frontier", ...), and its inverse (nullopt for an unknown name).
std::string_view ToString(NoTargetReason reason);
std::optional<NoTargetReason> ParseNoTargetReason(std::string_view name);

// What kind of Voronoi cell a strategy decided in.
enum class CellKind : uint8_t {
  kNone = 0,   // "none": the strategy used no cell (nearest, cost, utility, rrt, ...)
  kGeodesic,   // "geodesic": a partition by path cost through the known map (voronoi, vrptr,
               // vrmatd3)
  kEuclidean,  // "euclidean": the straight-line partition of the paper's equation 1
};
std::string_view ToString(CellKind kind);
std::optional<CellKind> ParseCellKind(std::string_view name);

// A run of map cells in one row: cells (x, y) for x in [x_begin, x_end). The compact form of a
// set of cells.
struct CellRun {
  int y = 0;
  int x_begin = 0;
  int x_end = 0;  // exclusive, > x_begin

  friend bool operator==(const CellRun&, const CellRun&) = default;
};

// The cell a strategy used for a robot. kGeodesic: "runs" are the map cells (in the geometry of
// the decision's merged map) that the strategy counted as the robot's, row by row (ascending y,
// then x; runs never touch or overlap), "polygon" empty. kEuclidean: "polygon" the cell's
// vertices [m] in "map", counter-clockwise, not closed; "runs" empty. kNone: both empty.
struct DecisionCell {
  CellKind kind = CellKind::kNone;
  std::vector<CellRun> runs;
  std::vector<Point2> polygon;  // [m]

  // The cells of "cells" (any order, duplicates allowed) as a geodesic cell's runs.
  static DecisionCell Geodesic(std::vector<Cell> cells);
  static DecisionCell Euclidean(std::vector<Point2> polygon);
  // How many map cells "runs" hold.
  int64_t CellCount() const;
  // Whether map cell "c" is one of "runs".
  bool Contains(Cell c) const;

  friend bool operator==(const DecisionCell&, const DecisionCell&) = default;
};

// The runs of the cells "c" of a row-major "geometry"-sized grid for which keep(index) is true,
// index = y * width + x. For partitions held as per-cell arrays.
template <typename Keep>
std::vector<CellRun> RunsWhere(const GridGeometry& geometry, Keep keep) {
  std::vector<CellRun> runs;
  const int w = geometry.width();
  const int h = geometry.height();
  for (int y = 0; y < h; ++y) {
    const int64_t row = static_cast<int64_t>(y) * w;
    int x = 0;
    while (x < w) {
      while (x < w && !keep(row + x)) ++x;
      if (x == w) break;
      const int begin = x;
      while (x < w && keep(row + x)) ++x;
      runs.push_back({y, begin, x});
    }
  }
  return runs;
}

// One robot's decision in one round.
struct DecisionRecord {
  RobotId robot;
  // The target [m] in "map", or nullopt with "no_target" saying why.
  std::optional<Point2> target;
  NoTargetReason no_target = NoTargetReason::kNone;
  // The robot's pose the decision was made from ("map" frame). Strategies may leave it; the
  // coordinator fills it from the robot's view.
  Pose2 pose;
  DecisionCell cell;
  // The decision's deadline passed before this robot's decision was complete: its target (if
  // any) is the best found by then, or it has none with no_target kOutOfTime.
  bool out_of_time = false;
  // The frame of "target", "pose" and "cell": "map", or for an odom robot not aligned yet its
  // own "<robot>/odom" (it is decided for on its own map; core/odom_alignment.h).
  GoalFrame frame = GoalFrame::kMap;

  friend bool operator==(const DecisionRecord&, const DecisionRecord&) = default;
};

// A record with no target for "reason" (never kNone).
DecisionRecord NoTarget(RobotId robot, NoTargetReason reason);

}  // namespace vorex
