#pragma once
// The coordinator: the decision server without any network. It merges the robots' scans into
// one map, keeps each robot's state, and asks a Strategy for goals. The daemon, the in-process
// simulator and the trainer all call it through DecisionService. It never sees ground truth.

#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "client/decision_service.h"
#include "core/astar.h"
#include "core/costmap.h"
#include "core/decision_record.h"
#include "core/log_odds_map.h"
#include "core/map_registration.h"
#include "policy/strategy.h"

namespace vorex {
namespace state {
class CoordinatorState;
class LogOddsCells;
}  // namespace state

// What every target the coordinator answers must satisfy, and what it answers instead. A target
// is sent only when it lies at least "min_distance" from the robot, and (with
// "require_known_free") in a cell IsTargetCell accepts (policy/exploration_snapshot.h: known
// free, p(occupied) < 0.35, and traversable on the decision costmap) that the robot reaches
// through known traversable cells (PlanPath without unknown, from the known free cell nearest
// the robot within 0.5 m). A target that fails is replaced by the "fallback" strategy's answer
// (one call for the round's rejected robots together, the other robots holding this round's
// accepted targets, and the rejected targets counting as failed ones), which must pass the
// same checks; with no fallback, or when its answer fails too, the robot gets no target.
// AnsweredDecision says which check failed and what the strategy had answered.
struct TargetGuard {
  // [m] The robots' goal tolerance (RobotStackParams::goal_tolerance, the REACHED radius): a
  // target closer than this is reached before the robot moves, a round that explores nothing.
  double min_distance = 0.3;
  bool require_known_free = true;
  std::string fallback = "nearest";  // a classical strategy's name; empty: no target instead

  // No checks at all: every answer passes as the strategy gave it.
  static TargetGuard Off() { return {0.0, false, ""}; }
};

// Odom robots (RobotHello without start pose, issue 14). Each keeps its own map, in its odom
// frame, from its own scans, and is decided for on it (by its own instance of the strategy,
// goals in GoalFrame::kOdom) until that map registers against the merged map
// (core/map_registration.h, RegisterMaps: a global search, accepted only when unambiguous and
// agreeing). Then its scans so far are merged under the transform, its later scans go into the
// merged map as they come, and it is decided for with the fleet (goals in "map"). Its estimate
// is then refined (RefineRegistration) against the map of the robots whose frames are certain
// (start poses known, or the robot that defined "map"), following odometry drift; when that map
// contradicts it (agreement below "keep_agreement" over enough overlap), the merge is undone:
// the merged map is rebuilt without its scans and the robot goes back to its own map.
struct AlignmentParams {
  // Stricter than RegisterMaps' defaults: a merge waits for more evidence, since a wrong one is
  // worse than none. A match is also taken only when the next registration, with more of the
  // robot's map, confirms it (within confirm_translation and confirm_rotation): a building with
  // rooms alike matches the first rooms a robot sees onto the wrong ones, and that match
  // falls apart as the robot sees more.
  RegistrationParams registration = [] {
    RegistrationParams p;
    p.min_points = 100;
    p.min_agreement = 0.95;
    // A search's cost grows with the points, the rotations (the map's extent) and the
    // translations (the reference's): bounded, so that a round never waits seconds for one.
    p.max_points = 300;
    p.max_nodes = 150'000;
    return p;
  }();
  // Registrations after the first that must find the same match before it is taken. More
  // accept fewer wrong merges and align later (README, "Robots whose start poses nobody
  // knows": on the hall 2 instead of 10 wrong estimates in 10 seeds, 75 % aligned instead of 90 %).
  int confirmations = 1;
  double confirm_translation = 0.3;  // [m]
  double confirm_rotation = 0.05;    // [rad]
  // [m^2] an unaligned robot's map is registered again once it knows this much more area.
  double attempt_every_m2 = 4.0;
  // [m^2] an aligned robot's estimate is refined and checked once its map knows this much more.
  double verify_every_m2 = 8.0;
  // [m^2] ... and searched for globally again (a match elsewhere) once it knows this much more.
  // A recheck that finds the match ambiguous (a distinct pose scoring nearly as well: rooms
  // alike, both now in that map) undoes the merge: a wrong merge is worse than none.
  double recheck_every_m2 = 60.0;
  double keep_agreement = 0.9;  // [0, 1] below it, over min_overlap_cells, the merge is undone
  // A refined estimate further than this from the current one is a new revision.
  double update_translation = 0.03;  // [m]
  double update_rotation = 0.01;     // [rad]
  double update_gain = 1.1;          // ... and scoring this many times the current one
  // Witnesses. The robots see each other on their LiDAR, so a robot of a certain frame whose
  // scan passed clearly through the place an odom robot would have stood at that moment, under
  // an estimate, saw that it was not there. A match that this many such scans contradict is
  // refused, and an estimate they contradict later is undone (Coordinator::Witnessed); 0: no
  // witness check (robots invisible to each other's LiDAR, whose scans would contradict every
  // right match). A periodic building (the hall's pillar field and rows of booths) matches a
  // robot's map onto a copy of the rooms it really is in, which no comparison of the two maps
  // can refuse while the rooms it really is in are unseen; the others' scans can. And a recheck
  // that finds an estimate ambiguous (rooms alike, both in the map now) keeps it when witnesses
  // saw the robot where it puts it at witness_scans places since it was matched, and none in
  // the window saw through it. Witnesses need the robots' stamps on one clock.
  int witness_scans = 2;
  double witness_window_s = 120.0;  // [s] the certain robots' scans kept as witnesses
  // [s] a witness is compared with the odom robot's pose interpolated between its scans around
  // the witness's stamp when those are at most witness_gap_s apart, else with its nearest scan
  // pose when that is within witness_time_s (the first or the last).
  double witness_gap_s = 1.0;
  double witness_time_s = 0.1;
  double witness_margin_m = 0.3;  // [m] a beam passed "clearly" beyond the robot's far side
  // [m] how far from where an estimate puts it the robot may have been (odometry drift): a
  // witness says "unseen" only when its beams ran past the whole disc of its radius plus this.
  double witness_tolerance_m = 0.15;
  double witness_spacing_m = 0.5;  // [m] between the places where witnesses saw it
};

struct CoordinatorConfig {
  GridGeometry map_geometry;  // the extent and resolution of the merged map
  std::string strategy = "cost";
  std::string policy;  // StrategyOptions::policy: a learned strategy's checkpoint file
  uint64_t seed = 0;   // handed to the strategy's Reset
  LogOddsParams log_odds;
  // Inflation for the decision costmap; robot_radius is raised to the largest robot's radius
  // plus "safety_margin", the margin the robots' own planners keep (RobotStackParams).
  InflationParams inflation;
  double safety_margin = 0.08;  // [m]
  // Unset: TargetGuard{} for a strategy made by name (what vorexd serves, and `vorex sim` and
  // `vorex eval` run), TargetGuard::Off() for one the caller made (the trainer's, which must
  // see its own actions' consequences, and the oracle's, whose targets may lie in space only
  // the ground truth knows).
  std::optional<TargetGuard> target_guard;
  // Each RequestGoals call's time budget for the strategy (Strategy::Decide's deadline, from
  // the call's start); zero: none, the answer never depends on time. Robots it leaves
  // undecided get no target with NoTargetReason::kOutOfTime.
  std::chrono::nanoseconds decision_budget{0};
  // The target coverage as a known share of the merged map (core/coverage.h KnownShare): once
  // the map has reached it, every robot is answered no target with NoTargetReason::kDone and
  // the strategy is not asked. Unset: never (the caller ends the episode; what `vorex sim` and
  // vorexd do today).
  std::optional<double> done_known_share;
  AlignmentParams alignment;  // odom robots
};

// Why the coordinator did not pass a strategy's target on (TargetGuard).
enum class TargetRejection {
  kNone,          // sent as the strategy answered (a target, or none)
  kTooClose,      // within TargetGuard::min_distance of the robot
  kNotKnownFree,  // outside the map, or in a cell IsTargetCell refuses (unknown, in-between,
                  // occupied, inscribed)
  kUnreachable,   // no path from the robot through known traversable cells
};
std::string_view ToString(TargetRejection rejection);

// One answered goal request: the strategy's decision record (core/decision_record.h) as the
// robot was answered, and what the coordinator adds. The database keeps it (storage/SCHEMA.md).
// Of the record: "target" is what the robot was sent (the fallback's answer when from_fallback)
// and "no_target" why there is none (kNoFrontier also when the TargetGuard refused the
// strategy's target and no fallback target passed); "pose" the robot's pose the decision was
// made from; "cell" the cell of the strategy (never the fallback's); "out_of_time" that the
// strategy's budget ran out before this robot's decision was complete.
struct AnsweredDecision : DecisionRecord {
  int step = 0;
  double stamp_s = 0.0;                      // [s]
  GoalStatus outcome = GoalStatus::kActive;  // filled in by ReportOutcome
  std::optional<double> outcome_stamp_s;     // [s] ReportOutcome's stamp
  // kNone unless the strategy's own target failed the TargetGuard; then "strategy_target" is
  // that target and "target" the fallback's answer (from_fallback) or none.
  TargetRejection rejected = TargetRejection::kNone;
  std::optional<Point2> strategy_target;
  bool from_fallback = false;
};

class Coordinator final : public DecisionService {
 public:
  // Throws std::invalid_argument for an unknown strategy name.
  explicit Coordinator(CoordinatorConfig config);
  // With a strategy made by the caller (the trainer's, which learns as it decides);
  // config.strategy and config.policy are then ignored.
  Coordinator(CoordinatorConfig config, std::unique_ptr<Strategy> strategy);

  RobotId Register(const RobotHello& hello) override;
  void Observe(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) override;
  // The strategy's decisions for "robots", each through the TargetGuard (see there): no
  // answered target is ever within the guard's min_distance of its robot, or (by default) in a
  // cell that is not known free and reachable. Each answer is kept as a decisions() record, in
  // the order of "robots"; a reply without a target carries the record's reason.
  std::vector<GoalReply> RequestGoals(std::span<const RobotId> robots, double stamp_s) override;
  void ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) override;
  void Leave(RobotId robot) override;
  // An odom robot's estimate of map -> odom (aligned, identity, for the one that defined
  // "map"); aligned false for a robot with a start pose. Throws std::out_of_range for an
  // unknown id.
  OdomAlignment alignment(RobotId robot) const override;
  // Why an odom robot's alignment is what it is, for logs: the last registration's reason
  // ("ambiguous: ...", "matched", "defines map"). Empty for a robot with a start pose.
  std::string alignment_reason(RobotId robot) const;
  // Merges undone so far.
  int64_t merges_undone() const { return merges_undone_; }
  // Whether any odom robot has registered (its episode is not checkpointed: its own map and
  // scans are not in the checkpoint).
  bool has_odom_robots() const { return has_odom_robots_; }

  // Takes a registered robot out of service (false) or back (true): out of service, it is left
  // out of every later decision's views (so of the Voronoi partition: its cell goes to the
  // others) and its goal is forgotten, as Leave does; back in service it is decided for again
  // from the next RequestGoals. Its observations still merge. Throws std::out_of_range for an
  // unknown id. Never call it for a robot that left.
  void SetInService(RobotId robot, bool in_service);
  // The target coverage of CoordinatorConfig::done_known_share from now on (nullopt: none).
  void SetDoneKnownShare(std::optional<double> share) { config_.done_known_share = share; }
  std::optional<double> done_known_share() const { return config_.done_known_share; }

  // A checkpoint (proto/episode_state.proto, server/episode_checkpoint.h): SaveState writes
  // everything the coordinator decides from except the merged map and the robots' last scans
  // (its robots, failed targets, step, the target coverage, the strategy's memory); SaveMap
  // the merged map's cells.
  void SaveState(state::CoordinatorState& out) const;
  void SaveMap(state::LogOddsCells& out) const;
  // Makes this coordinator, made with the saved one's config and nothing registered yet, the
  // saved one: "map" (SaveMap's; null: the map stays empty) becomes the merged map, and the
  // robots have no scan until they next observe. Decisions made from then on are the ones
  // the saved coordinator would make given the same map. decisions() starts empty. Throws
  // std::invalid_argument, naming the field, for a state it cannot take (a map of another
  // geometry, a non-finite pose, duplicate robot ids).
  void RestoreState(const state::CoordinatorState& saved, const state::LogOddsCells* map);

  const LogOddsMap& merged_map() const { return merged_; }
  // Every answered decision, in the order answered.
  const std::vector<AnsweredDecision>& decisions() const { return decisions_; }
  // RequestGoals calls whose strategy ran out of its decision_budget (some record out_of_time).
  int64_t out_of_time_rounds() const { return out_of_time_rounds_; }
  // The most goals with a target any robot has been given (the episode's step count T; the
  // wire's GoalReply::step counts every answer, targetless ones too).
  int step() const { return step_; }
  // The latest pose of a registered robot (its start pose before any scan). Throws
  // std::out_of_range for an unknown id.
  Pose2 robot_pose(RobotId robot) const;
  // Where an odom robot started and where it is, in its own odom frame: the pose of its first
  // observation and its latest (before any observation both are the odom origin); nullopt
  // for a robot with a start pose, whose poses are in map. What a return home compares and
  // drives to. Throws std::out_of_range for an unknown id.
  struct OdomPoses {
    Pose2 start, latest;
  };
  std::optional<OdomPoses> odom_poses(RobotId robot) const;

  // What the witnesses (AlignmentParams::witness_scans) say of odom robot "robot" under
  // "map_from_odom": the scans of other robots of certain frames stamped within reach of one of
  // its poses (witness_gap_s, witness_time_s) whose beams across the disc of its radius plus
  // witness_tolerance_m around where it puts it all ran on past that disc by witness_margin_m
  // or more (at least two beams): "unseen"; and the places, witness_spacing_m apart, where a
  // beam through the core of its disc (half its radius) ended on it: "seen".
  struct WitnessCount {
    int unseen = 0;
    int seen = 0;
    std::vector<Point2> seen_at;  // those places, in its odom frame
  };
  // Throws std::out_of_range for an unknown robot; all zero for one that is not an odom robot
  // (or the one defining "map").
  WitnessCount witnesses(RobotId robot, const Pose2& map_from_odom) const;
  // Every estimate of the odom robots' frames so far, in the order made (a new revision each:
  // aligned, refined, matched elsewhere, undone; the robot defining "map" has its identity at
  // registration): what storage's alignments table keeps (storage/SCHEMA.md).
  const std::vector<std::pair<RobotId, OdomAlignment>>& alignment_log() const {
    return alignment_log_;
  }

  std::string_view strategy_name() const { return strategy_->Name(); }

 private:
  struct Robot {
    RobotId id;
    std::string name;
    RobotSpec spec;
    Pose2 pose;
    LaserScan last_scan;
    bool has_scan = false;
    std::optional<Point2> goal;
    std::vector<Point2> past_goals;
    int goals_issued = 0;       // answers with a target: the episode's step count T
    int answers = 0;            // every answer, with a target or not: GoalReply::step
    int open_decision = -1;     // index into decisions_ of the goal in progress
    int64_t known_at_goal = 0;  // merged-map known cells when its goal was decided
    bool active = true;
    // Odom robots (AlignmentParams). "pose" is in "map" once aligned; before, it is not used.
    bool odom = false;
    bool defines_map = false;  // the first odom robot without any robot of known start
    OdomAlignment alignment;
    std::string alignment_reason;
    Pose2 odom_pose;
    std::optional<Pose2> first_odom_pose;  // an odom robot's first observation's
    double last_stamp_s = 0.0;
    std::unique_ptr<Coordinator> solo;  // its own map and decisions (made at its first scan)
    RobotId solo_id;
    CellBox own_box;  // the cells of its own map its scans touched
    struct LoggedScan {
      double stamp_s;  // [s]
      Pose2 pose;      // its odom pose
      LaserScan scan;
    };
    std::vector<LoggedScan> scan_log;  // every scan, in the order observed
    int64_t known_at_attempt = 0, known_at_verify = 0, known_at_recheck = 0;  // own-map cells
    bool goal_in_odom = false;       // its open goal was decided on its own map
    std::optional<Pose2> candidate;  // an accepted match awaiting confirmation
    int confirmations = 0;           // ... by this many registrations since
    // The places (odom frame), witness_spacing_m apart, where witnesses saw it under its
    // estimate since that was matched (refinements keep them; an undo clears them).
    std::vector<Point2> seen_at;
  };
  bool InMap(const Robot& robot) const { return !robot.odom || robot.alignment.aligned; }
  void IntegrateMerged(const Pose2& pose, const LaserScan& scan);
  // Registration attempts and checks of the odom robots (AlignmentParams), at "stamp_s".
  void UpdateAlignments();
  // "robot" is aligned by "match" (its transform, score, agreement): a new revision.
  void SetAlignment(Robot& robot, const RegistrationResult& match, const char* reason);
  void MergeOwnScans(Robot& robot);
  void UndoMerge(Robot& robot, const std::string& why);
  // witnesses() of "robot", an odom robot.
  WitnessCount Witnessed(const Robot& robot, const Pose2& map_from_odom) const;
  // The decisions for "ids" (robots in "map"): replies and records, in the order of "ids",
  // nothing kept in decisions_ yet.
  void DecideInMap(std::span<const RobotId> ids, double stamp_s, std::vector<GoalReply>& replies,
                   std::vector<AnsweredDecision>& records);
  Robot& Get(RobotId id);
  // The check "target" fails for a robot at "pose", or kNone. Labels components_ as needed.
  TargetRejection Check(const Pose2& pose, Point2 target);

  // A goal during which the merged map gained fewer known cells than this made no progress.
  static constexpr int64_t kMinProgressCells = 5;

  CoordinatorConfig config_;
  std::unique_ptr<Strategy> strategy_;
  TargetGuard guard_;
  std::unique_ptr<Strategy> fallback_;  // null without one
  LogOddsMap merged_;
  // The decision map and costmap, kept up to date window by window: "dirty_" holds every cell
  // whose value changed since they were last brought up to date with "merged_", and
  // "decision_inflation_" the parameters "costmap_" was inflated with ("has_costmap_").
  OccupancyGrid map_;
  Costmap costmap_;
  InflationParams decision_inflation_;
  bool has_costmap_ = false;
  CellBox dirty_;
  // The components of "costmap_" (ExplorationPlanOptions()) as far as labelled: handed to the
  // strategies in DecisionContext::components and read by Check, so that a round flood-fills
  // each component once; made again whenever "costmap_" changes.
  std::unique_ptr<TraversableComponents> components_;
  std::map<RobotId, Robot> robots_;
  std::vector<AnsweredDecision> decisions_;
  int64_t out_of_time_rounds_ = 0;
  std::vector<Point2> failed_targets_;
  // Odom robots: the map of the scans of the robots whose frames are certain (start pose
  // known, or the robot defining "map"), kept once an odom robot may merge by registration;
  // the boxes of "merged_" and of it that scans touched.
  std::optional<LogOddsMap> base_;
  // The scans of the robots of certain frames within AlignmentParams::witness_window_s of the
  // newest, kept with base_ (Witnessed).
  struct Witness {
    double stamp_s;
    Pose2 pose;  // in "map"
    LaserScan scan;
  };
  std::deque<Witness> witnesses_;
  CellBox merged_box_, base_box_;
  bool has_odom_robots_ = false;
  int64_t merges_undone_ = 0;
  std::vector<std::pair<RobotId, OdomAlignment>> alignment_log_;
  int next_id_ = 0;  // the next RobotId's value
  int step_ = 0;
  double first_stamp_s_ = -1.0;
};

}  // namespace vorex
