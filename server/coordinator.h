#pragma once
// The coordinator: the decision server without any network. It merges the robots' scans into
// one map, keeps each robot's state, and asks a Strategy for goals. The daemon, the in-process
// simulator and the trainer all call it through DecisionService. It never sees ground truth.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "client/decision_service.h"
#include "core/costmap.h"
#include "core/log_odds_map.h"
#include "policy/strategy.h"

namespace vorex {

struct CoordinatorConfig {
  GridGeometry map_geometry;  // the extent and resolution of the merged map
  std::string strategy = "cost";
  std::string policy;  // StrategyOptions::policy: a learned strategy's checkpoint file
  uint64_t seed = 0;  // handed to the strategy's Reset
  LogOddsParams log_odds;
  // Inflation for the decision costmap; robot_radius is raised to the largest robot's radius
  // plus "safety_margin", the margin the robots' own planners keep (RobotStackParams).
  InflationParams inflation;
  double safety_margin = 0.08;  // [m]
};

// One answered goal request: what a run's log and database keep.
struct DecisionRecord {
  RobotId robot = 0;
  int step = 0;
  double stamp_s = 0.0;  // [s]
  Pose2 pose;            // the robot's pose when it was decided
  std::optional<Point2> target;
  GoalStatus outcome = GoalStatus::kActive;  // filled in by ReportOutcome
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
  std::vector<GoalReply> RequestGoals(std::span<const RobotId> robots, double stamp_s) override;
  void ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) override;
  void Leave(RobotId robot) override;

  const LogOddsMap& merged_map() const { return merged_; }
  const std::vector<DecisionRecord>& decisions() const { return decisions_; }
  // The highest step any robot has reached (the episode's step count T).
  int step() const { return step_; }
  // The latest pose of a registered robot (its start pose before any scan). Throws
  // std::out_of_range for an unknown id.
  Pose2 robot_pose(RobotId robot) const;
  std::string_view strategy_name() const { return strategy_->Name(); }

 private:
  struct Robot {
    std::string name;
    RobotSpec spec;
    Pose2 pose;
    LaserScan last_scan;
    bool has_scan = false;
    std::optional<Point2> goal;
    std::vector<Point2> past_goals;
    int goals_issued = 0;
    int open_decision = -1;     // index into decisions_ of the goal in progress
    int64_t known_at_goal = 0;  // merged-map known cells when its goal was decided
    bool active = true;
  };
  Robot& Get(RobotId id);

  // A goal during which the merged map gained fewer known cells than this made no progress.
  static constexpr int64_t kMinProgressCells = 5;

  CoordinatorConfig config_;
  std::unique_ptr<Strategy> strategy_;
  LogOddsMap merged_;
  // The decision map and costmap, kept up to date window by window: "dirty_" holds every cell
  // a scan may have touched since they were last brought up to date with "merged_", and
  // "decision_inflation_" the parameters "costmap_" was inflated with ("has_costmap_").
  OccupancyGrid map_;
  Costmap costmap_;
  InflationParams decision_inflation_;
  bool has_costmap_ = false;
  CellBox dirty_;
  std::map<RobotId, Robot> robots_;
  std::vector<DecisionRecord> decisions_;
  std::vector<Point2> failed_targets_;
  RobotId next_id_ = 0;
  int step_ = 0;
  double first_stamp_s_ = -1.0;
};

}  // namespace vorex
