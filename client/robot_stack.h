#pragma once
// The robot-side navigation stack, as a real robot runs it: its own log-odds map from its own
// scans, A* on an inflated costmap of that map, a path follower, and a goal executor that says
// how each goal ended. In-process and deterministic; no network and no simulator inside.

#include <cstdint>
#include <optional>
#include <vector>

#include "client/path_follower.h"
#include "core/astar.h"
#include "core/costmap.h"
#include "core/goal_status.h"
#include "core/grid_geometry.h"
#include "core/laser_scan.h"
#include "core/log_odds_map.h"
#include "core/occupancy_grid.h"
#include "core/pose.h"
#include "core/robot_spec.h"

namespace vorex {

struct RobotStackParams {
  double goal_tolerance = 0.3;  // [m]: the goal is reached when the robot's centre is this close
  // Minimum simulated time between two replans triggered by map updates [s]. A replan (costmap
  // inflation + A*) runs only when the map changed since the last one.
  double replan_period = 1.0;
  // On such a periodic replan, update the costmap but run A* only when the path left to drive
  // is no longer traversable on it (a cell of it became inscribed or lethal); a path that is
  // still clear is kept (like Nav2's "replan only if the path becomes invalid" tree). Off (the
  // default, as Nav2's default tree, which replans at 1 Hz): A* runs on every periodic replan.
  // Replans forced by an obstacle on the path ahead (below) always run A*. On, exploration is
  // 4-16 % faster in simulated time and the warehouse episode needs about 30 % less CPU, but
  // every trajectory changes, and the README's tables were measured with it off.
  bool keep_clear_path = false;
  // How much of the path ahead of the robot is checked for new obstacles after each scan [m].
  double blocked_check_distance = 2.0;
  // Minimum time between two replans forced by an obstacle on the path ahead [s].
  double blocked_replan_period = 0.2;
  // The robot is stuck (kBlocked) when, while commanded to move, it has not moved
  // "stuck_radius" [m] away from where it was for "stuck_timeout" [s] of commanded motion.
  double stuck_timeout = 10.0;
  double stuck_radius = 0.25;
  // When the goal (or the robot's own) cell is inscribed or lethal, plan to (from) the nearest
  // traversable cell within this distance instead [m]; none there gives kUnreachable.
  double goal_snap_radius = 0.5;
  double start_snap_radius = 0.3;
  // Every command is checked along its arc against the robot's own map before it is sent: a
  // command whose disc (radius + this clearance) would meet a known obstacle within its
  // stopping horizon is slowed, and finally replaced by a turn in place [m].
  double collision_clearance = 0.02;
  // Recovery, as Nav2's back-up behaviour: after "backup_after" [s] of commanded motion without
  // progress, reverse for "backup_duration" [s] at "backup_speed" [m/s] (when the way behind is
  // clear), then replan. The stuck timeout still ends the goal if this does not help.
  double backup_after = 3.0;
  double backup_duration = 1.5;
  double backup_speed = 0.15;
  // Time budget of a goal [s], fixed when the first path is planned:
  //   budget = time_budget_factor * path_length / max_linear_speed + time_budget_slack,
  // counted from SetGoal(); replans do not extend it. Exceeding it gives kTimedOut.
  double time_budget_factor = 3.0;
  double time_budget_slack = 20.0;  // [s]
  // Costmap: cells closer than RobotSpec::radius + safety_margin to an obstacle are inscribed
  // (the planner keeps the robot's centre out of them), then cost decays as below. The margin
  // absorbs the follower cutting corners and map cells that the LiDAR has only half seen.
  double safety_margin = 0.08;       // [m]
  double inflation_radius = 0.55;    // [m]
  double cost_scaling_factor = 5.0;  // [1/m]
  // A* on the costmap; allow_unknown is on (as in Nav2), the deadline is ignored.
  PlanOptions planner;
  PathFollowerParams follower;
  LogOddsParams log_odds;
  // Record the cells that become known for TakeNewlyKnownCells() (the simulator's metrics).
  bool track_newly_known = false;
};

// Counters of the work done, for tests and benchmarks.
struct RobotStackStats {
  int64_t scans = 0;            // scans integrated
  int64_t replans = 0;          // costmap builds + A* runs, the first plan of each goal included
  int64_t blocked_replans = 0;  // replans forced by an obstacle found on the path ahead
  int64_t kept_paths = 0;       // periodic replans that kept a clear path (keep_clear_path)
};

class RobotStack {
 public:
  // "extent": the robot's map covers this grid of the shared "map" frame (start poses are
  // known, so every robot's map is in the same frame).
  RobotStack(GridGeometry extent, RobotSpec spec, RobotStackParams params = {});

  // Integrates a scan taken with the LiDAR at "sensor_pose" (map frame) into the robot's map.
  // Cheap; the costmap is rebuilt later, on the next replan.
  void IntegrateScan(const Pose2& sensor_pose, const LaserScan& scan);

  // Starts a new goal "target" [m] at time "now_s" [s], replacing (cancelling) any current one.
  // The status is kActive until an Update() ends it; the first path is planned on the next
  // Update(), which sets kUnreachable when there is none.
  void SetGoal(Point2 target, double now_s);
  // Drops the current goal; the status is left as it was and Update() returns zero commands.
  void Cancel();

  // One control tick for the robot at "pose" (map frame) at time "now_s" [s], "dt" [s] after
  // the previous tick. Returns the velocity command to apply until the next tick: a zero
  // command when there is no active goal or the goal ended on this tick, else the follower's
  // accel-limited command. Replans (costmap inflation + A*) run here, only when needed.
  VelocityCommand Update(const Pose2& pose, double now_s, double dt);

  // kActive while a goal is being driven to (and before the first goal); else how the last
  // goal ended.
  GoalStatus status() const { return status_; }
  // The active goal's target as given to SetGoal(); nullopt when no goal is active.
  std::optional<Point2> goal() const;
  // The point actually planned to: the target, or the traversable cell it was snapped to.
  std::optional<Point2> planned_goal() const;
  // Time [s] at which the active goal times out (+infinity before its first plan).
  double goal_deadline() const { return deadline_s_; }
  // Length [m] of the last path planned for the active goal.
  double path_length() const { return path_length_m_; }

  const LogOddsMap& map() const { return map_; }
  // With params.track_newly_known: the cells (row-major indices of "extent") that became known
  // since the last call, each once, so a caller can keep coverage metrics incrementally.
  std::vector<int64_t> TakeNewlyKnownCells() { return map_.TakeNewlyKnown(); }
  OccupancyGrid MapSnapshot() const { return map_.ToOccupancyGrid(); }
  // The costmap of the last replan (empty before the first one).
  const Costmap& costmap() const { return costmap_; }
  // The path [m] being followed, robot end first; empty when no goal is active.
  const std::vector<Point2>& path() const { return follower_.path(); }
  const RobotStackStats& stats() const { return stats_; }
  const RobotSpec& spec() const { return spec_; }
  const RobotStackParams& params() const { return params_; }

 private:
  // Outcome of a replan attempt.
  enum class PlanOutcome { kPlanned, kNoPath };

  void RebuildCostmap();
  // Rebuilds the costmap and plans from "position" to the target; on success the follower
  // gets the new path.
  PlanOutcome Replan(Point2 position, double now_s);
  // True when the next "blocked_check_distance" of the path crosses a cell that is not
  // traversable on "costmap_".
  bool PathAheadBlockedOnCostmap() const;
  // True when a cell of the path left to drive (after the follower's progress, to its end) is
  // not traversable on "costmap_".
  bool PathLeftBlockedOnCostmap() const;
  // Cheap test on the raw map, no inflation: an obstacle within the robot's radius of the
  // path ahead.
  bool PathAheadBlockedOnMap() const;
  // The traversable cell nearest to "c" within "radius" [m], known cells before unknown ones;
  // "c" itself when traversable; nullopt when there is none.
  std::optional<Cell> NearestTraversable(Cell c, double radius) const;
  // True when the disc driven from "pose" at "cmd" meets a known obstacle of the robot's map
  // within the distance it needs to stop (and at least "min_horizon" [s] of driving).
  bool CommandCollides(const Pose2& pose, const VelocityCommand& cmd, double min_horizon) const;
  // "cmd" if it is collision-free, else the slowest safe variant (a turn in place at worst).
  VelocityCommand SafeCommand(const Pose2& pose, VelocityCommand cmd, double dt) const;
  void EndGoal(GoalStatus status);

  GridGeometry extent_;
  RobotSpec spec_;
  RobotStackParams params_;
  LogOddsMap map_;
  OccupancyGrid occupancy_;  // map_ as of the last costmap build
  CellBox dirty_;            // cells whose value changed since the last costmap build
  Costmap costmap_;
  PathFollower follower_;
  RobotStackStats stats_;

  GoalStatus status_ = GoalStatus::kActive;
  bool has_goal_ = false;
  bool planned_ = false;  // the first path of the active goal was planned
  Point2 target_;
  Point2 planned_target_;
  double goal_start_s_ = 0.0;
  double deadline_s_ = 0.0;
  double path_length_m_ = 0.0;  // [m], of the last planned path

  bool map_changed_ = false;      // scans arrived since the last costmap build
  bool map_checked_ = true;       // the path was checked against the raw map since the last scan
  bool blocked_pending_ = false;  // an obstacle was found ahead; replan when allowed
  double last_replan_s_ = 0.0;
  VelocityCommand last_command_;
  bool stuck_anchor_valid_ = false;
  Point2 stuck_anchor_;
  double stuck_elapsed_s_ = 0.0;
  double driving_stuck_s_ = 0.0;  // the part of stuck_elapsed_s_ spent commanding |v| > 0
  double backup_until_s_ = -1.0;  // reversing until this time (recovery)
  bool backed_up_ = false;        // the recovery ran since the robot last made progress
};

}  // namespace vorex
