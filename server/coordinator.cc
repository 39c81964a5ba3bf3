#include "server/coordinator.h"

#include <algorithm>
#include <cassert>
#include <stdexcept>

namespace vorex {

Coordinator::Coordinator(CoordinatorConfig config)
    : config_(std::move(config)),
      strategy_(MakeStrategy(config_.strategy)),
      merged_(config_.map_geometry, config_.log_odds) {
  strategy_->Reset(config_.seed);
}

Coordinator::Robot& Coordinator::Get(RobotId id) {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + std::to_string(id));
  return it->second;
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
}

std::vector<GoalReply> Coordinator::RequestGoals(std::span<const RobotId> ids, double stamp_s) {
  if (first_stamp_s_ < 0.0) first_stamp_s_ = stamp_s;
  for (RobotId id : ids) Get(id);  // validates every id before any state changes

  const OccupancyGrid map = merged_.ToOccupancyGrid();
  InflationParams inflation = config_.inflation;
  for (const auto& [id, robot] : robots_) {
    if (robot.active) {
      inflation.robot_radius =
          std::max(inflation.robot_radius, robot.spec.radius + config_.safety_margin);
    }
  }
  inflation.unknown_is_obstacle = false;
  const Costmap costmap = InflateObstacles(map, inflation);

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
