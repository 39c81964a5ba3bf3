#include "client/robot_stack.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "core/raycast.h"

namespace vorex {
namespace {

// A linear command at least this fast is an attempt to drive somewhere [m/s].
constexpr double kDrivingSpeed = 0.05;

bool IsZero(const VelocityCommand& c) { return c.linear == 0.0 && c.angular == 0.0; }

}  // namespace

RobotStack::RobotStack(GridGeometry extent, RobotSpec spec, RobotStackParams params)
    : extent_(extent),
      spec_(spec),
      params_(params),
      map_(extent, params.log_odds),
      follower_(spec, params.follower) {
  map_.set_track_newly_known(params.track_newly_known);
}

void RobotStack::IntegrateScan(const Pose2& sensor_pose, const LaserScan& scan) {
  map_.Integrate(sensor_pose, scan);
  ++stats_.scans;
  map_changed_ = true;
  dirty_ = dirty_.Union(map_.TakeChangedBox());
  map_checked_ = false;
}

void RobotStack::SetGoal(Point2 target, double now_s) {
  has_goal_ = true;
  planned_ = false;
  blocked_pending_ = false;
  status_ = GoalStatus::kActive;
  target_ = target;
  planned_target_ = target;
  goal_start_s_ = now_s;
  deadline_s_ = std::numeric_limits<double>::infinity();
  follower_.SetPath({});
  stuck_elapsed_s_ = 0.0;
  stuck_anchor_valid_ = false;
  driving_stuck_s_ = 0.0;
  backup_until_s_ = -1.0;
  backed_up_ = false;
}

void RobotStack::Cancel() {
  has_goal_ = false;
  follower_.SetPath({});
  last_command_ = {};
}

std::optional<Point2> RobotStack::goal() const {
  if (!has_goal_) return std::nullopt;
  return target_;
}

std::optional<Point2> RobotStack::planned_goal() const {
  if (!has_goal_) return std::nullopt;
  return planned_target_;
}

void RobotStack::EndGoal(GoalStatus status) {
  status_ = status;
  has_goal_ = false;
  follower_.SetPath({});
  last_command_ = {};
}

void RobotStack::RebuildCostmap() {
  InflationParams inflation;
  inflation.robot_radius = spec_.radius + params_.safety_margin;
  inflation.inflation_radius = params_.inflation_radius;
  inflation.cost_scaling_factor = params_.cost_scaling_factor;
  inflation.unknown_is_obstacle = false;
  // The first build covers the whole map; later ones only what scans touched since.
  if (costmap_.geometry().cell_count() == 0) {
    occupancy_ = map_.ToOccupancyGrid();
    costmap_ = InflateObstacles(occupancy_, inflation);
  } else {
    map_.RefreshOccupancyGrid(occupancy_, dirty_);
    costmap_.Reinflate(occupancy_, inflation, dirty_);
  }
  dirty_ = {};
  map_changed_ = false;
}

std::optional<Cell> RobotStack::NearestTraversable(Cell c, double radius) const {
  const bool allow_unknown = params_.planner.allow_unknown;
  if (costmap_.IsTraversable(c, allow_unknown)) return c;
  const int r = extent_.CeilCells(radius);
  const double r2 = radius * radius;
  // Known cells first: an unknown cell next to a wall is as likely the wall's inside.
  std::optional<Cell> best_known, best_unknown;
  double known_d2 = std::numeric_limits<double>::infinity();
  double unknown_d2 = known_d2;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const double ex = extent_.LengthOf(dx), ey = extent_.LengthOf(dy);
      const double d2 = ex * ex + ey * ey;
      if (d2 > r2) continue;
      const Cell n{c.x + dx, c.y + dy};
      if (!costmap_.IsTraversable(n, allow_unknown)) continue;
      if (costmap_.At(n) == Costmap::kNoInformation) {
        if (d2 < unknown_d2) {
          best_unknown = n;
          unknown_d2 = d2;
        }
      } else if (d2 < known_d2) {
        best_known = n;
        known_d2 = d2;
      }
    }
  }
  return best_known ? best_known : best_unknown;
}

bool RobotStack::CommandCollides(const Pose2& pose, const VelocityCommand& cmd,
                                 double min_horizon) const {
  const double v = cmd.linear, w = cmd.angular;
  if (v == 0.0) return false;  // a disc turning in place sweeps nothing new
  // The arc length the base needs to stop from |v| (braking at max_linear_accel), plus a
  // little, and at least "min_horizon" of driving at |v|.
  const double stop_m = v * v / (2.0 * spec_.max_linear_accel) + 0.1;
  const double horizon = std::max(min_horizon, stop_m / std::abs(v));  // [s]
  const double radius = spec_.radius + params_.collision_clearance;
  const double res = extent_.resolution();
  const double step = std::max(extent_.LengthOf(0.5), 0.02) / std::abs(v);  // [s] per sample
  const int reach = extent_.CeilCells(radius);
  Pose2 p = pose;
  for (double t = step; t <= horizon + 1e-9; t += step) {
    p.x += v * step * std::cos(p.yaw + 0.5 * w * step);
    p.y += v * step * std::sin(p.yaw + 0.5 * w * step);
    p.yaw += w * step;
    const Cell centre = extent_.UnboundedCellOf(p.position());
    for (int dy = -reach; dy <= reach; ++dy) {
      for (int dx = -reach; dx <= reach; ++dx) {
        const Cell c{centre.x + dx, centre.y + dy};
        if (!extent_.Contains(c) || map_.ValueAt(c) < OccupancyGrid::kObstacleThreshold) continue;
        // Distance from the disc centre to the cell's square.
        const Point2 lo = extent_.CornerOf(c);
        const double ex = std::max({lo.x - p.x, 0.0, p.x - (lo.x + res)});
        const double ey = std::max({lo.y - p.y, 0.0, p.y - (lo.y + res)});
        if (std::hypot(ex, ey) < radius) {
          // Only obstacles the motion gets closer to count: a disc already touching a wall
          // may still drive away from or along it.
          const Point2 cell_centre = extent_.CenterOf(c);
          if (Distance(p.position(), cell_centre) < Distance(pose.position(), cell_centre)) {
            return true;
          }
        }
      }
    }
  }
  return false;
}

VelocityCommand RobotStack::SafeCommand(const Pose2& pose, VelocityCommand cmd, double dt) const {
  if (!CommandCollides(pose, cmd, 0.5)) return cmd;
  // Slow down as fast as the base can and try the same arc slower.
  const double slower = std::max(0.0, std::abs(cmd.linear) - spec_.max_linear_accel * dt);
  for (const double v : {slower, 0.5 * slower}) {
    const VelocityCommand c{std::copysign(v, cmd.linear), cmd.angular};
    if (v >= kDrivingSpeed && !CommandCollides(pose, c, 0.5)) return c;
  }
  // A small dynamic-window search: the slow collision-free arc that ends nearest to the point
  // the follower is steering for (as a local planner would), else a turn towards it.
  const Point2 aim = follower_.PointAhead(params_.follower.lookahead_distance);
  constexpr double kHorizon = 1.0;  // [s]
  constexpr int kTurnSamples = 6;   // per side
  std::optional<VelocityCommand> best;
  double best_score = std::numeric_limits<double>::infinity();
  for (const double v : {0.05, 0.1, 0.2}) {
    for (int k = -kTurnSamples; k <= kTurnSamples; ++k) {
      const VelocityCommand c{v, spec_.max_angular_speed * k / kTurnSamples};
      if (CommandCollides(pose, c, kHorizon)) continue;
      Pose2 p = pose;
      for (int i = 0; i < 10; ++i) {
        const double h = kHorizon / 10;
        p.x += c.linear * h * std::cos(p.yaw + 0.5 * c.angular * h);
        p.y += c.linear * h * std::sin(p.yaw + 0.5 * c.angular * h);
        p.yaw += c.angular * h;
      }
      const double score = Distance(p.position(), aim);
      if (score < best_score) {
        best_score = score;
        best = c;
      }
    }
  }
  if (best) return *best;
  const double bearing = NormalizeAngle(std::atan2(aim.y - pose.y, aim.x - pose.x) - pose.yaw);
  return {0.0, std::copysign(0.5 * spec_.max_angular_speed, bearing)};
}

RobotStack::PlanOutcome RobotStack::Replan(Point2 position, double now_s) {
  RebuildCostmap();
  last_replan_s_ = now_s;
  blocked_pending_ = false;
  ++stats_.replans;

  const Cell robot_cell = extent_.UnboundedCellOf(position);
  const Cell target_cell = extent_.UnboundedCellOf(target_);
  const std::optional<Cell> start = NearestTraversable(robot_cell, params_.start_snap_radius);
  const std::optional<Cell> goal = NearestTraversable(target_cell, params_.goal_snap_radius);
  if (!start || !goal) return PlanOutcome::kNoPath;

  PlanOptions options = params_.planner;
  options.deadline = Deadline::Never();
  const PlanResult plan = PlanPath(costmap_, *start, *goal, options);
  if (plan.status != PlanStatus::kFound) return PlanOutcome::kNoPath;

  std::vector<Point2> path;
  path.reserve(plan.cells.size() + 1);
  // Drive from where the robot is; when it stands on a blocked cell, via the snapped start.
  path.push_back(position);
  for (size_t i = (*start == robot_cell) ? 1 : 0; i < plan.cells.size(); ++i) {
    path.push_back(extent_.CenterOf(plan.cells[i]));
  }
  // End at the exact target when its own cell was planned to.
  if (*goal == target_cell) {
    if (path.size() > 1)
      path.back() = target_;
    else
      path.push_back(target_);
  }
  planned_target_ = path.back();
  path_length_m_ = 0.0;
  for (size_t i = 1; i < path.size(); ++i) path_length_m_ += Distance(path[i - 1], path[i]);
  follower_.SetPath(std::move(path));
  return PlanOutcome::kPlanned;
}

bool RobotStack::PathAheadBlockedOnCostmap() const {
  if (costmap_.geometry().cell_count() == 0) return false;
  const std::vector<Point2>& path = follower_.path();
  const bool allow_unknown = params_.planner.allow_unknown;
  double travelled = 0.0;
  for (size_t i = follower_.progress_segment() + 1; i < path.size(); ++i) {
    travelled += Distance(path[i - 1], path[i]);
    if (travelled > params_.blocked_check_distance) break;
    if (!costmap_.IsTraversable(extent_.UnboundedCellOf(path[i]), allow_unknown)) return true;
  }
  return false;
}

bool RobotStack::PathLeftBlockedOnCostmap() const {
  if (costmap_.geometry().cell_count() == 0) return false;
  const std::vector<Point2>& path = follower_.path();
  const bool allow_unknown = params_.planner.allow_unknown;
  for (size_t i = follower_.progress_segment() + 1; i < path.size(); ++i) {
    if (!costmap_.IsTraversable(extent_.UnboundedCellOf(path[i]), allow_unknown)) return true;
  }
  return false;
}

bool RobotStack::PathAheadBlockedOnMap() const {
  const std::vector<Point2>& path = follower_.path();
  const double res = extent_.resolution();
  const int r = extent_.CeilCells(spec_.radius);
  // The same test as the costmap's "inscribed": an obstacle cell centre within the radius.
  const double r2 = spec_.radius * spec_.radius + 1e-12;
  double travelled = 0.0;
  for (size_t i = follower_.progress_segment() + 1; i < path.size(); ++i) {
    travelled += Distance(path[i - 1], path[i]);
    if (travelled > params_.blocked_check_distance) break;
    const Cell c = extent_.UnboundedCellOf(path[i]);
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if ((dx * dx + dy * dy) * res * res > r2) continue;
        const Cell n{c.x + dx, c.y + dy};
        if (extent_.Contains(n) && map_.ValueAt(n) >= OccupancyGrid::kObstacleThreshold) {
          return true;
        }
      }
    }
  }
  return false;
}

VelocityCommand RobotStack::Update(const Pose2& pose, double now_s, double dt) {
  if (!has_goal_) {
    last_command_ = {};
    return {};
  }
  const Point2 position = pose.position();

  if (Distance(position, target_) <= params_.goal_tolerance ||
      (planned_ && Distance(position, planned_target_) <= params_.goal_tolerance)) {
    EndGoal(GoalStatus::kReached);
    return {};
  }

  if (!planned_) {
    if (Replan(position, now_s) != PlanOutcome::kPlanned) {
      EndGoal(GoalStatus::kUnreachable);
      return {};
    }
    planned_ = true;
    deadline_s_ = goal_start_s_ +
                  params_.time_budget_factor * path_length_m_ / spec_.max_linear_speed +
                  params_.time_budget_slack;
  }

  if (now_s >= deadline_s_) {
    EndGoal(GoalStatus::kTimedOut);
    return {};
  }

  // New scans: a cheap look for obstacles on the path ahead, on the raw map.
  if (!map_checked_) {
    map_checked_ = true;
    if (PathAheadBlockedOnMap()) blocked_pending_ = true;
  }
  const double since_replan = now_s - last_replan_s_;
  const bool forced = blocked_pending_ && since_replan >= params_.blocked_replan_period;
  const bool periodic = map_changed_ && since_replan >= params_.replan_period;
  bool keep = false;
  if (periodic && !forced && params_.keep_clear_path) {
    RebuildCostmap();
    last_replan_s_ = now_s;
    keep = !PathLeftBlockedOnCostmap();
    if (keep) ++stats_.kept_paths;
  }
  if ((forced || periodic) && !keep) {
    if (forced) ++stats_.blocked_replans;
    if (Replan(position, now_s) != PlanOutcome::kPlanned) {
      // Keep a path that is still clear (e.g. the robot only brushed an inflated cell);
      // otherwise there is no way left.
      if (forced || PathAheadBlockedOnCostmap()) {
        EndGoal(GoalStatus::kBlocked);
        return {};
      }
    }
  }

  // Recovery in progress: reverse, then replan from wherever it got to.
  if (backup_until_s_ >= 0.0) {
    if (now_s < backup_until_s_) {
      const VelocityCommand back{-params_.backup_speed, 0.0};
      if (!CommandCollides(pose, back, 0.5)) {
        last_command_ = back;
        return last_command_;
      }
    }
    backup_until_s_ = -1.0;
    blocked_pending_ = true;  // replan on the next tick
    last_command_ = {};
    return last_command_;
  }

  // Stuck: commanded to move without getting anywhere.
  if (!stuck_anchor_valid_ || Distance(position, stuck_anchor_) >= params_.stuck_radius) {
    stuck_anchor_ = position;
    stuck_anchor_valid_ = true;
    stuck_elapsed_s_ = 0.0;
    driving_stuck_s_ = 0.0;
    backed_up_ = false;
  } else if (!IsZero(last_command_)) {
    stuck_elapsed_s_ += dt;
    // Only time spent trying to drive counts towards the back-up; turning in place does not.
    if (std::abs(last_command_.linear) >= kDrivingSpeed) driving_stuck_s_ += dt;
    if (stuck_elapsed_s_ >= params_.stuck_timeout) {
      EndGoal(GoalStatus::kBlocked);
      return {};
    }
    if (!backed_up_ && driving_stuck_s_ >= params_.backup_after) {
      backed_up_ = true;
      backup_until_s_ = now_s + params_.backup_duration;
    }
  }

  last_command_ = SafeCommand(pose, follower_.ComputeCommand(pose, last_command_, dt), dt);
  return last_command_;
}

}  // namespace vorex
