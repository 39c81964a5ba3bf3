#pragma once
// The decision interface: every exploration strategy, classical or learned, chooses the next
// target point of the robots that need one, from the merged map and the robots' states alone.
// No strategy ever sees the ground truth.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/costmap.h"
#include "core/deadline.h"
#include "core/decision_record.h"
#include "core/goal_status.h"
#include "core/laser_scan.h"
#include "core/occupancy_grid.h"
#include "core/pose.h"
#include "core/robot_id.h"

namespace vorex {

class TraversableComponents;  // core/astar.h

// What the decision server knows of one robot.
struct RobotView {
  RobotId id;
  Pose2 pose;                       // in the merged "map" frame
  double radius = 0.105;            // [m]
  bool needs_goal = false;          // this robot is asking for a target now
  std::optional<Point2> goal;       // its target in progress (or already chosen this round)
  std::vector<Point2> past_goals;   // its earlier targets, oldest first
  const LaserScan* scan = nullptr;  // its latest scan (null when none yet); for learned policies
};

struct DecisionContext {
  const OccupancyGrid& map;           // the merged map
  const Costmap& costmap;             // "map" inflated by the robots' radius (unknown not lethal)
  std::span<const RobotView> robots;  // every active robot, ascending id
  int step = 0;                       // the decision round, from 1
  double time_s = 0.0;                // [s] of simulated (or wall) time since the episode began
  // Targets whose goals ended unreachable, blocked or timed out this episode, oldest first:
  // a strategy should not send a robot there again.
  std::span<const Point2> failed_targets = {};
  // Optional: the components of "costmap"'s cells a path through known space may enter
  // (TraversableComponents for ExplorationPlanOptions(), policy/exploration_snapshot.h), made
  // for this costmap and shared by the round's callers so that each component is flood-filled
  // once per round (the coordinator's; null: each snapshot labels its own). Labelled lazily:
  // one thread at a time.
  TraversableComponents* components = nullptr;
};

class Strategy {
 public:
  virtual ~Strategy() = default;

  virtual std::string_view Name() const = 0;
  // Starts a new episode; every random choice after this derives from "seed".
  virtual void Reset(uint64_t seed) = 0;
  // One record (core/decision_record.h) for every robot with needs_goal, in ascending id
  // order. A robot decided earlier in the same call counts as having that goal for the later
  // ones. A record without a target says why (kNoFrontier when nothing this robot reaches is
  // left); its cell is the one the strategy decided in (CellKind::kNone when it used none).
  // "deadline" is checked between robots (and where a strategy says so, between candidates):
  // once it has passed, the robots still to decide get no target with kOutOfTime, a robot
  // being decided keeps the best target found so far, and both are marked out_of_time. With
  // Deadline::Never() the answer is exactly the one without a deadline.
  virtual std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline deadline) = 0;
  // How a target it chose ended (for blacklists and learning); the default ignores it.
  virtual void OnOutcome(RobotId /*robot*/, Point2 /*target*/, GoalStatus /*status*/) {}
  // The memory the strategy carries from round to round (a learned policy's recurrent state),
  // for a daemon's checkpoint; empty for a strategy that keeps none beyond its seed.
  // RestoreState takes what SaveState gave (of the same strategy and policy) after Reset, and
  // throws std::invalid_argument for bytes it cannot read.
  virtual std::string SaveState() const { return {}; }
  virtual void RestoreState(std::string_view /*state*/) {}
};

// A strategy's record for "view": "target", or none with kNoFrontier; the view's pose; "cell".
DecisionRecord RecordFor(const RobotView& view, std::optional<Point2> target,
                         DecisionCell cell = {});

// "decided" (a strategy's records of one call) completed for a deadline that passed: every
// robot of "context" with needs_goal that has no record in it gets one without a target, with
// kOutOfTime and out_of_time set, and from its view's pose. Returned in ascending id order.
std::vector<DecisionRecord> CompleteOutOfTime(const DecisionContext& context,
                                              std::vector<DecisionRecord> decided);

// What a strategy may be built with beyond its name.
struct StrategyOptions {
  StrategyOptions() = default;
  explicit StrategyOptions(std::string policy_file, std::string name_parameters = {})
      : policy(std::move(policy_file)), parameters(std::move(name_parameters)) {}

  // A learned strategy's checkpoint file; empty: the checkpoint shipped for that strategy.
  // Classical strategies ignore it.
  std::string policy;
  // What follows "NAME:" in the name asked for ("search=0" of "vrptr:search=0"); empty when
  // none. Only strategies registered as taking parameters get it.
  std::string parameters;
};

using StrategyMaker = std::function<std::unique_ptr<Strategy>(const StrategyOptions&)>;

// The strategies MakeStrategy knows, in the order `vorex eval` lists them: the classical ones,
// then every one added with RegisterStrategy, in the order added.
std::vector<std::string> StrategyNames();
// A new strategy by name. "utility" and "voronoi" also take their weights after the name,
// e.g. "utility:w_gain=0.6:w_distance=0.2:w_overlap=0.1" (the others keep their defaults);
// "joint" its planner's parameters ("joint:options=4", see policy/joint_planner.h); a
// registered strategy that takes parameters gets them in StrategyOptions::parameters. Throws
// std::invalid_argument naming the unknown strategy and listing the known ones; a maker may throw
// std::runtime_error (e.g. a checkpoint that does not load).
std::unique_ptr<Strategy> MakeStrategy(std::string_view name, const StrategyOptions& options = {});
// Adds (or replaces) a strategy for MakeStrategy. Layers below policy/ cannot be linked from
// here, so the learned strategies are added at start-up by the programs that link them (see
// policy/learned/). Not thread-safe: call before any MakeStrategy from another thread.
// With "takes_parameters", "NAME:..." reaches "make" with StrategyOptions::parameters set.
void RegisterStrategy(std::string name, StrategyMaker make, bool takes_parameters = false);

}  // namespace vorex
