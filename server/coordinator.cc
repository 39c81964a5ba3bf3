#include "server/coordinator.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include "core/astar.h"
#include "core/coverage.h"
#include "core/deadline.h"
#include "policy/exploration_snapshot.h"
#include "proto/convert.h"
#include "proto/episode_state.pb.h"

namespace vorex {
namespace {

// "config" with the guard a strategy made by name gets when none is set.
CoordinatorConfig GuardedByDefault(CoordinatorConfig config) {
  if (!config.target_guard) config.target_guard = TargetGuard{};
  return config;
}

}  // namespace

std::string_view ToString(TargetRejection rejection) {
  switch (rejection) {
    case TargetRejection::kNone:
      return "none";
    case TargetRejection::kTooClose:
      return "too_close";
    case TargetRejection::kNotKnownFree:
      return "not_known_free";
    case TargetRejection::kUnreachable:
      return "unreachable";
  }
  return "none";
}

Coordinator::Coordinator(CoordinatorConfig config)
    : Coordinator(GuardedByDefault(config),
                  MakeStrategy(config.strategy, StrategyOptions{config.policy})) {}

Coordinator::Coordinator(CoordinatorConfig config, std::unique_ptr<Strategy> strategy)
    : config_(std::move(config)),
      strategy_(std::move(strategy)),
      guard_(config_.target_guard.value_or(TargetGuard::Off())),
      merged_(config_.map_geometry, config_.log_odds) {
  if (!strategy_) throw std::invalid_argument("Coordinator: no strategy");
  if (!guard_.fallback.empty()) fallback_ = MakeStrategy(guard_.fallback);
  strategy_->Reset(config_.seed);
  if (fallback_) fallback_->Reset(config_.seed);
}

TargetRejection Coordinator::Check(const Pose2& pose, Point2 target) {
  if (!std::isfinite(target.x) || !std::isfinite(target.y)) return TargetRejection::kNotKnownFree;
  if (Distance(pose.position(), target) < guard_.min_distance) return TargetRejection::kTooClose;
  if (!guard_.require_known_free) return TargetRejection::kNone;
  const std::optional<Cell> cell = map_.geometry().CellOf(target);
  if (!cell || !IsTargetCell(map_, costmap_, *cell)) return TargetRejection::kNotKnownFree;
  const std::optional<Cell> start =
      NearestTraversableCell(map_, costmap_, pose.position(), SnapshotOptions{}.start_snap_radius);
  // The answer PlanPath would give (Connected, core/astar.h), from the round's components: the
  // start's component is mostly labelled already (by the strategy's snapshot).
  if (!start) return TargetRejection::kUnreachable;
  const uint32_t component = components_->Label(*start);
  if (component == 0 || components_->ComponentOf(*cell) != component) {
    return TargetRejection::kUnreachable;
  }
  return TargetRejection::kNone;
}

Coordinator::Robot& Coordinator::Get(RobotId id) {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + ToString(id));
  return it->second;
}

Pose2 Coordinator::robot_pose(RobotId id) const {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + ToString(id));
  return it->second.pose;
}

RobotId Coordinator::Register(const RobotHello& hello) {
  const RobotId id(next_id_++);
  Robot robot;
  robot.name = hello.name;
  robot.spec = hello.spec;
  robot.pose = hello.start_pose.value_or(Pose2{});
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
    components_.reset();
    map_ = merged_.ToOccupancyGrid();
    costmap_ = InflateObstacles(map_, inflation);
    decision_inflation_ = inflation;
    has_costmap_ = true;
  } else if (!dirty_.empty()) {
    components_.reset();
    merged_.RefreshOccupancyGrid(map_, dirty_);
    costmap_.Reinflate(map_, inflation, dirty_);
  }
  dirty_ = {};
  if (!components_) {
    components_ = std::make_unique<TraversableComponents>(costmap_, ExplorationPlanOptions());
  }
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
      map, costmap, views, round, stamp_s - first_stamp_s_, failed_targets_, components_.get()};
  const Deadline deadline = config_.decision_budget > std::chrono::nanoseconds::zero()
                                ? Deadline::In(config_.decision_budget)
                                : Deadline::Never();
  std::vector<DecisionRecord> decided;
  if (config_.done_known_share && KnownShare(merged_) >= *config_.done_known_share) {
    for (RobotId id : ids) decided.push_back(NoTarget(id, NoTargetReason::kDone));
  } else {
    decided = strategy_->Decide(context, deadline);
  }

  // Each of the strategy's answers through the guard.
  std::map<RobotId, AnsweredDecision> guarded;
  std::vector<Point2> failed = failed_targets_;  // and this round's rejected targets
  bool out_of_time = false;
  for (RobotId id : ids) {
    AnsweredDecision& g = guarded[id];
    const auto it = std::find_if(decided.begin(), decided.end(),
                                 [id](const DecisionRecord& d) { return d.robot == id; });
    if (it != decided.end()) static_cast<DecisionRecord&>(g) = *it;
    g.robot = id;
    g.pose = Get(id).pose;
    out_of_time = out_of_time || g.out_of_time;
    if (g.target) {
      g.no_target = NoTargetReason::kNone;
      g.rejected = Check(g.pose, *g.target);
    } else if (g.no_target == NoTargetReason::kNone) {
      g.no_target = NoTargetReason::kNoFrontier;
    }
    if (g.rejected == TargetRejection::kNone) continue;
    g.strategy_target = g.target;
    g.target.reset();
    g.no_target = NoTargetReason::kNoFrontier;
    failed.push_back(*g.strategy_target);
  }
  if (out_of_time) {
    ++out_of_time_rounds_;
  }
  if (fallback_ && failed.size() > failed_targets_.size()) {
    // One fallback decision for the rejected robots together; the other robots keep this
    // round's accepted answers, and the rejected targets count as failed ones. The fallback
    // has no budget: it is what a rejected robot gets instead.
    std::vector<RobotView> fallback_views = views;
    for (RobotView& view : fallback_views) {
      const auto g = guarded.find(view.id);
      view.needs_goal = g != guarded.end() && g->second.rejected != TargetRejection::kNone;
      if (g != guarded.end() && !view.needs_goal) view.goal = g->second.target;
    }
    const DecisionContext fallback_context{
        map, costmap, fallback_views, round, stamp_s - first_stamp_s_, failed, components_.get()};
    for (const DecisionRecord& d : fallback_->Decide(fallback_context, Deadline::Never())) {
      const auto g = guarded.find(d.robot);
      if (g == guarded.end() || g->second.rejected == TargetRejection::kNone || !d.target) {
        continue;
      }
      if (Check(Get(d.robot).pose, *d.target) == TargetRejection::kNone) {
        g->second.target = d.target;
        g->second.no_target = NoTargetReason::kNone;
        g->second.from_fallback = true;
      }
    }
  }

  std::vector<GoalReply> replies;
  replies.reserve(ids.size());
  for (RobotId id : ids) {
    Robot& robot = Get(id);
    AnsweredDecision& g = guarded[id];
    GoalReply reply;
    reply.robot = id;
    reply.target = g.target;
    reply.no_target = g.no_target;
    robot.goal = reply.target;
    robot.known_at_goal = merged_.CountKnown();
    if (reply.target) {
      robot.past_goals.push_back(*reply.target);
      ++robot.goals_issued;
    }
    reply.step = ++robot.answers;
    step_ = std::max(step_, robot.goals_issued);
    robot.open_decision = static_cast<int>(decisions_.size());
    g.step = reply.step;
    g.stamp_s = stamp_s;
    g.outcome = reply.target ? GoalStatus::kActive : GoalStatus::kUnreachable;
    decisions_.push_back(std::move(g));
    if (!reply.target) robot.open_decision = -1;
    replies.push_back(reply);
  }
  return replies;
}

void Coordinator::ReportOutcome(RobotId id, GoalStatus status, double stamp_s) {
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
  if (robot.open_decision >= 0) {
    decisions_[robot.open_decision].outcome = status;
    decisions_[robot.open_decision].outcome_stamp_s = stamp_s;
  }
  robot.open_decision = -1;
  robot.goal.reset();
}

void Coordinator::SetInService(RobotId id, bool in_service) {
  Robot& robot = Get(id);
  robot.active = in_service;
  if (!in_service) robot.goal.reset();
}

void Coordinator::Leave(RobotId id) {
  Robot& robot = Get(id);
  robot.active = false;
  robot.goal.reset();
}

void Coordinator::SaveState(state::CoordinatorState& out) const {
  out.Clear();
  for (const auto& [id, robot] : robots_) {
    state::CoordinatorRobot& r = *out.add_robots();
    r.set_id(static_cast<uint32_t>(id.value));
    r.set_name(robot.name);
    *r.mutable_spec() = wire::ToWire(robot.spec);
    *r.mutable_pose() = wire::ToWire(robot.pose);
    if (robot.goal) *r.mutable_goal() = wire::ToWire(*robot.goal);
    for (const Point2& p : robot.past_goals) *r.add_past_goals() = wire::ToWire(p);
    r.set_goals_issued(robot.goals_issued);
    r.set_answers(robot.answers);
    r.set_known_at_goal(robot.known_at_goal);
    r.set_active(robot.active);
  }
  for (const Point2& p : failed_targets_) *out.add_failed_targets() = wire::ToWire(p);
  out.set_next_id(next_id_);
  out.set_step(step_);
  out.set_first_stamp_s(first_stamp_s_);
  out.set_out_of_time_rounds(out_of_time_rounds_);
  out.set_has_done_known_share(config_.done_known_share.has_value());
  out.set_done_known_share(config_.done_known_share.value_or(0.0));
  out.set_strategy_state(strategy_->SaveState());
}

void Coordinator::SaveMap(state::LogOddsCells& out) const {
  *out.mutable_geometry() = wire::ToWire(merged_.geometry());
  out.mutable_log_odds()->Assign(merged_.log_odds().begin(), merged_.log_odds().end());
  out.set_observed(std::string(merged_.observed().begin(), merged_.observed().end()));
}

void Coordinator::RestoreState(const state::CoordinatorState& saved,
                               const state::LogOddsCells* map) {
  if (!robots_.empty()) throw std::invalid_argument("RestoreState: robots are registered");
  std::map<RobotId, Robot> robots;
  for (const state::CoordinatorRobot& r : saved.robots()) {
    const RobotId id(static_cast<int>(r.id()));
    if (static_cast<int>(r.id()) >= saved.next_id() || robots.contains(id)) {
      throw std::invalid_argument("coordinator.robots: robot id " + std::to_string(r.id()) +
                                  " is repeated or not below next_id");
    }
    Robot robot;
    robot.name = r.name();
    robot.spec = wire::FromWire(r.spec(), "coordinator.robots.spec").ValueOrThrow();
    robot.pose = wire::FromWire(r.pose(), "coordinator.robots.pose").ValueOrThrow();
    if (r.has_goal())
      robot.goal = wire::FromWire(r.goal(), "coordinator.robots.goal").ValueOrThrow();
    for (const auto& p : r.past_goals()) {
      robot.past_goals.push_back(wire::FromWire(p, "coordinator.robots.past_goals").ValueOrThrow());
    }
    robot.goals_issued = r.goals_issued();
    robot.answers = r.answers();
    robot.known_at_goal = r.known_at_goal();
    robot.active = r.active();
    robots.emplace(id, std::move(robot));
  }
  std::vector<Point2> failed;
  for (const auto& p : saved.failed_targets()) {
    failed.push_back(wire::FromWire(p, "coordinator.failed_targets").ValueOrThrow());
  }
  if (map) {
    const GridGeometry geometry = wire::FromWire(map->geometry(), "map.geometry").ValueOrThrow();
    if (!(geometry == merged_.geometry())) {
      throw std::invalid_argument("map.geometry: not the geometry of the episode's merged map");
    }
    merged_ = LogOddsMap::FromCells(geometry, config_.log_odds,
                                    {map->log_odds().begin(), map->log_odds().end()},
                                    {map->observed().begin(), map->observed().end()});
  }
  if (!saved.strategy_state().empty()) strategy_->RestoreState(saved.strategy_state());
  robots_ = std::move(robots);
  failed_targets_ = std::move(failed);
  next_id_ = saved.next_id();
  step_ = saved.step();
  first_stamp_s_ = saved.first_stamp_s();
  out_of_time_rounds_ = saved.out_of_time_rounds();
  config_.done_known_share =
      saved.has_done_known_share() ? std::optional<double>(saved.done_known_share()) : std::nullopt;
  decisions_.clear();
  has_costmap_ = false;  // the decision map and costmap are made anew from "merged_"
  components_.reset();
  dirty_ = {};
}

}  // namespace vorex
