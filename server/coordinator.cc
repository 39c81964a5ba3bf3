#include "server/coordinator.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

namespace vorex {

Coordinator::Coordinator(CoordinatorConfig config)
    : Coordinator(config, MakeStrategy(config.strategy, StrategyOptions{config.policy})) {}

Coordinator::Coordinator(CoordinatorConfig config, std::unique_ptr<Strategy> strategy)
    : config_(std::move(config)),
      strategy_(std::move(strategy)),
      merged_(config_.map_geometry, config_.log_odds) {
  if (!strategy_) throw std::invalid_argument("Coordinator: no strategy");
  strategy_->Reset(config_.seed);
}

Coordinator::Robot& Coordinator::Get(RobotId id) {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + std::to_string(id));
  return it->second;
}

Pose2 Coordinator::robot_pose(RobotId id) const {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + std::to_string(id));
  return it->second.pose;
}

RobotId Coordinator::Register(const RobotHello& hello) {
  const RobotId id = next_id_++;
  Robot robot;
  robot.name = hello.name;
  robot.spec = hello.spec;
  robot.pose = hello.start_pose;
  robots_.emplace(id, std::move(robot));
  return id;
}

void Coordinator::Observe(RobotId id, double stamp_s, const Pose2& pose, const LaserScan& scan) {
  Robot& robot = Get(id);
  if (first_stamp_s_ < 0.0) first_stamp_s_ = stamp_s;
  robot.pose = pose;
  robot.last_scan = scan;
  robot.has_scan = true;
  merged_.Integrate(pose, scan);
  // Integrate touches only cells within the beams' reach of the sensor (range_max, plus the
  // 1 %-of-a-cell push of a hit, within one cell).
  const GridGeometry& geometry = merged_.geometry();
  const CellBox touched =
      std::isfinite(scan.range_max)
          ? geometry.BoxAround(pose.position(), scan.range_max + geometry.resolution())
          : CellBox{0, 0, geometry.width(), geometry.height()};
  dirty_ = dirty_.Union(touched);
}

namespace {

bool SameInflation(const InflationParams& a, const InflationParams& b) {
  return a.robot_radius == b.robot_radius && a.inflation_radius == b.inflation_radius &&
         a.cost_scaling_factor == b.cost_scaling_factor &&
         a.unknown_is_obstacle == b.unknown_is_obstacle;
}

}  // namespace

std::vector<GoalReply> Coordinator::RequestGoals(std::span<const RobotId> ids, double stamp_s) {
  if (first_stamp_s_ < 0.0) first_stamp_s_ = stamp_s;
  for (RobotId id : ids) Get(id);  // validates every id before any state changes

  InflationParams inflation = config_.inflation;
  for (const auto& [id, robot] : robots_) {
    if (robot.active) {
      inflation.robot_radius =
          std::max(inflation.robot_radius, robot.spec.radius + config_.safety_margin);
    }
  }
  inflation.unknown_is_obstacle = false;
  // Equal to ToOccupancyGrid() and InflateObstacles() of the whole map, recomputed only where
  // scans since the last decision can have changed it.
  if (!has_costmap_ || !SameInflation(inflation, decision_inflation_)) {
    map_ = merged_.ToOccupancyGrid();
    costmap_ = InflateObstacles(map_, inflation);
    decision_inflation_ = inflation;
    has_costmap_ = true;
  } else if (!dirty_.empty()) {
    merged_.RefreshOccupancyGrid(map_, dirty_);
    costmap_.Reinflate(map_, inflation, dirty_);
  }
  dirty_ = {};
  const OccupancyGrid& map = map_;
  const Costmap& costmap = costmap_;

  std::vector<RobotView> views;
  for (const auto& [id, robot] : robots_) {
    if (!robot.active) continue;
    RobotView view;
    view.id = id;
    view.pose = robot.pose;
    view.radius = robot.spec.radius;
    view.needs_goal = std::find(ids.begin(), ids.end(), id) != ids.end();
    view.goal = view.needs_goal ? std::nullopt : robot.goal;
    view.past_goals = robot.past_goals;
    view.scan = robot.has_scan ? &robot.last_scan : nullptr;
    views.push_back(std::move(view));
  }
  const int round = step_ + 1;
  const DecisionContext context{
      map, costmap, views, round, stamp_s - first_stamp_s_, failed_targets_};
  const std::vector<GoalDecision> decisions = strategy_->Decide(context);

  std::vector<GoalReply> replies;
  replies.reserve(ids.size());
  for (RobotId id : ids) {
    Robot& robot = Get(id);
    const auto it = std::find_if(decisions.begin(), decisions.end(),
                                 [id](const GoalDecision& d) { return d.robot == id; });
    GoalReply reply;
    reply.robot = id;
    reply.target = it == decisions.end() ? std::nullopt : it->target;
    robot.goal = reply.target;
    robot.known_at_goal = merged_.CountKnown();
    if (reply.target) {
      robot.past_goals.push_back(*reply.target);
      ++robot.goals_issued;
    }
    reply.step = std::max(robot.goals_issued, 1);
    step_ = std::max(step_, robot.goals_issued);
    robot.open_decision = static_cast<int>(decisions_.size());
    decisions_.push_back({id, reply.step, stamp_s, robot.pose, reply.target,
                          reply.target ? GoalStatus::kActive : GoalStatus::kUnreachable});
    if (!reply.target) robot.open_decision = -1;
    replies.push_back(reply);
  }
  return replies;
}

void Coordinator::ReportOutcome(RobotId id, GoalStatus status, double /*stamp_s*/) {
  Robot& robot = Get(id);
  if (robot.goal) {
    strategy_->OnOutcome(id, *robot.goal, status);
    // A goal that failed, or that was reached without the merged map learning anything
    // (a frontier no scan can see into, e.g. a nook behind clutter), is not worth a second try.
    const bool no_progress = merged_.CountKnown() - robot.known_at_goal < kMinProgressCells;
    if ((status != GoalStatus::kReached && status != GoalStatus::kActive) || no_progress) {
      failed_targets_.push_back(*robot.goal);
    }
  }
  if (robot.open_decision >= 0) decisions_[robot.open_decision].outcome = status;
  robot.open_decision = -1;
  robot.goal.reset();
}

void Coordinator::Leave(RobotId id) {
  Robot& robot = Get(id);
  robot.active = false;
  robot.goal.reset();
}

}  // namespace vorex
