#pragma once
// The work every classical strategy shares within one Decide call: the frontiers of the merged
// map with the goal cell of each, and a path-cost field from each robot. Computed once per
// call, from the DecisionContext alone (never the ground truth).

#include <memory>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include "core/astar.h"
#include "core/frontier.h"
#include "policy/strategy.h"

namespace vorex {

// A frontier a robot may be sent to.
struct FrontierCandidate {
  int frontier_index = 0;  // into ExplorationSnapshot::frontiers
  // The frontier's nearest_reachable cell when IsTargetCell holds there, else the target cell
  // nearest to it (within SnapshotOptions::goal_snap_radius) that a robot with a computed
  // field reaches.
  Cell goal_cell;
  Point2 goal;  // [m], centre of "goal_cell": the target handed to a robot
};

// Where one robot can drive to.
struct RobotField {
  RobotId id;
  Point2 position;  // [m], map frame
  // The traversable known-free cell the field grows from: the robot's own cell, or the nearest
  // such cell within SnapshotOptions::start_snap_radius; nullopt when there is none.
  std::optional<Cell> start;
  // Grown only as far as it is read (see LazyDistanceField: one thread at a time); no source
  // unless computed.
  LazyDistanceField field;
  // SnapshotOptions::reachability_only: the label of the start's component in "components"
  // (ExplorationSnapshot::components) for a robot that would have had a field, else 0.
  const TraversableComponents* components = nullptr;
  uint32_t component = 0;

  bool computed() const { return field.has_source(); }
  // Path cost [m] from the robot to "c"; +infinity when unreachable, outside the grid, or when
  // the field was not computed (always, with SnapshotOptions::reachability_only). Grows the
  // field as far as "c".
  double PathCost(Cell c) const;
  // std::isfinite(PathCost(c)) of the field, without growing it; with
  // SnapshotOptions::reachability_only what the field would have answered (the same
  // component), without one.
  bool Reachable(Cell c) const {
    if (component != 0) {
      return components->geometry().Contains(c) && components->ComponentOf(c) == component;
    }
    return field.Reachable(c);
  }
};

struct SnapshotOptions {
  FrontierOptions frontier;
  double start_snap_radius = 0.5;      // [m]
  bool fields_for_all_robots = false;  // false: fields only for robots with needs_goal
  // true: every field is grown completely (a strategy that reads every candidate's cost), in
  // parallel, once the candidates are known, unless there is none (the fields then stay lazy);
  // false: fields grow only as far as they are read. The answers are the same either way.
  bool complete_fields = true;
  // true: no robot gets a distance field (none is allocated or grown); RobotField::Reachable
  // answers from the components as the field would have, PathCost is +infinity, computed() is
  // false. For a strategy that reads reachability alone (cost); "complete_fields" is ignored.
  bool reachability_only = false;
  // A frontier whose goal lies this close to a target that failed earlier in the episode
  // (DecisionContext::failed_targets) is no candidate [m].
  double failed_target_radius = 0.5;
  // [m] How far a frontier's goal may move from its nearest_reachable cell to a cell that
  // IsTargetCell accepts; a frontier with none that close is no candidate.
  double goal_snap_radius = 1.0;
};

struct ExplorationSnapshot {
  // The components the robots' fields answer Reachable() from (one flood fill per component
  // for the whole fleet): DecisionContext::components when given, else "own_components";
  // declared first so that they outlive the fields.
  std::unique_ptr<TraversableComponents> own_components;
  TraversableComponents* components = nullptr;
  std::vector<Frontier> frontiers;
  // Frontiers with a goal cell (see FrontierCandidate) not near a failed target, same order.
  std::vector<FrontierCandidate> candidates;
  std::vector<RobotField> robots;  // parallel to DecisionContext::robots
  // NearestFrontierGoal has grown the lazy fields in parallel (see there).
  mutable bool fields_pregrown = false;
};

// The plan options of every distance field here: paths through known traversable cells only,
// so "reachable" agrees with Frontier::nearest_reachable; cost weighting as PlanPath's default.
PlanOptions ExplorationPlanOptions();

// A cell a robot may be sent to: known free with confidence (value kFree, p(occupied) < 0.35:
// what a saved map shows as free) and traversable on "costmap" through known space. Cells of
// in-between value, which OccupancyGrid::IsFree counts as free and frontier detection treats as
// free space, were seen both free and hit, e.g. the rows of a thick wall the scans only grazed:
// no target lies there. "c" must be in the grid.
bool IsTargetCell(const OccupancyGrid& map, const Costmap& costmap, Cell c);

// True when "goal" [m] lies within "radius" [m] of a target that failed earlier in the episode
// (DecisionContext::failed_targets).
bool NearFailedTarget(const DecisionContext& context, Point2 goal,
                      double radius = SnapshotOptions{}.failed_target_radius);

// With "options.complete_fields" the robots' fields are completed on ThreadPool::Shared()
// (core/thread_pool.h), one robot per work item; the snapshot is the same whatever the pool's
// size (each field's search is its own, and nothing is reduced across robots).
ExplorationSnapshot MakeExplorationSnapshot(const DecisionContext& context,
                                            const SnapshotOptions& options = {});

// The cell nearest to "p" [m] (by centre distance, ties to the lower index) that the costmap
// marks traversable and the map known free, within "max_radius" [m]; nullopt when none.
std::optional<Cell> NearestTraversableCell(const OccupancyGrid& map, const Costmap& costmap,
                                           Point2 p, double max_radius);

// The cell nearest to "p" [m] within "max_radius" [m] that "robot" can reach and IsTargetCell
// accepts; nullopt when none.
std::optional<Cell> NearestReachableCell(const OccupancyGrid& map, const Costmap& costmap,
                                         const RobotField& robot, Point2 p, double max_radius);

// The smallest distance [m] from "p" to the centre of any of "cells"; +infinity when empty.
double MinDistanceToCells(const GridGeometry& geometry, Point2 p, std::span<const Cell> cells);

// Goals other robots are already driving to, and goals given earlier in this Decide call.
// A frontier is taken for robot "self" when a goal of another robot lies within "goal_radius"
// of the frontier's goal point or within "cell_radius" of one of its cells. IsTaken remembers,
// per frontier, which goals it compared already and which matched, so that each goal is
// compared with each frontier's cells once, whichever robot asks: one thread at a time, and
// the frontiers it was asked about must outlive it (a snapshot's, within one Decide call).
class TakenGoals {
 public:
  // Starts with the goal of every robot that has one and does not ask for a new one.
  explicit TakenGoals(const DecisionContext& context, double goal_radius = 1.0,
                      double cell_radius = 0.5);

  void Add(RobotId robot, Point2 goal);
  // The goals [m] of every robot except "self".
  std::vector<Point2> GoalsOfOthers(RobotId self) const;
  // "frontier" may be null (then only "goal" is compared).
  bool IsTaken(RobotId self, Point2 goal, const Frontier* frontier,
               const GridGeometry& geometry) const;

 private:
  struct Entry {
    RobotId robot;
    Point2 goal;
  };
  // Of one frontier's goal point: the robots of the goals in entries_[0, checked) that take it.
  struct Memo {
    Point2 goal;
    size_t checked = 0;
    std::vector<RobotId> taken_by;
  };
  bool Takes(const Entry& e, Point2 goal, const Frontier* frontier,
             const GridGeometry& geometry) const;

  std::vector<Entry> entries_;
  double goal_radius_;  // [m]
  double cell_radius_;  // [m]
  mutable std::unordered_map<const Frontier*, Memo> memo_;
};

// The goal [m] of the frontier "robot" reaches at the least path cost, preferring frontiers
// not taken by another robot; nullopt when it reaches none. Grows the field only as far as the
// answer needs; the first call on a snapshot first grows every robot's lazy field in parallel
// (ThreadPool::Shared()) as far as its nearest reachable candidate, which changes no answer.
std::optional<Point2> NearestFrontierGoal(const ExplorationSnapshot& snapshot,
                                          const RobotField& robot, const TakenGoals& taken,
                                          const GridGeometry& geometry);

// The index of the largest "score" among entries that are "eligible", preferring those not
// "taken": the best untaken one, else the best taken one; nullopt when none is eligible. Ties
// go to the lower index. All three spans have one entry per option.
std::optional<size_t> PickBest(std::span<const double> score, std::span<const char> eligible,
                               std::span<const char> taken);

// Maps "values" linearly onto [0, 1] (min -> 0, max -> 1) over the entries with "mask" set; all
// map to "if_constant" when they are equal. Entries without "mask" become 0.
std::vector<double> NormalizeMinMax(std::span<const double> values, std::span<const char> mask,
                                    double if_constant = 1.0);

}  // namespace vorex
