#include "client/robot_stack.h"

#include <cmath>
#include <limits>
#include <utility>

#include "core/raycast.h"

namespace vorex {
namespace {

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
  const double reach = std::min(scan.range_max, 1e3) + extent_.resolution();  // [m]
  dirty_ = dirty_.Union(extent_.BoxAround(sensor_pose.position(), reach));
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
  const int r = static_cast<int>(std::ceil(radius / extent_.resolution()));
  const double r2 = radius * radius;
  // Known cells first: an unknown cell next to a wall is as likely the wall's inside.
  std::optional<Cell> best_known, best_unknown;
  double known_d2 = std::numeric_limits<double>::infinity();
  double unknown_d2 = known_d2;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const double ex = dx * extent_.resolution(), ey = dy * extent_.resolution();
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

double RobotStack::ClearDistanceAhead(const Pose2& pose) const {
  const double horizon =
      spec_.max_linear_speed * spec_.max_linear_speed / (2.0 * spec_.max_linear_accel) +
      spec_.radius + params_.obstacle_stop_margin + 0.5;
  const auto is_obstacle = [this](Cell c) {
    return map_.ValueAt(c) >= OccupancyGrid::kObstacleThreshold;
  };
  // Three rays across the front of the disc; the outer ones inside its edge, so that a wall
  // the robot passes alongside does not count.
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double half_width = 0.5 * spec_.radius;
  double nearest = std::numeric_limits<double>::infinity();
  for (const double offset : {0.0, half_width, -half_width}) {
    const Point2 origin{pose.x - s * offset, pose.y + c * offset};
    const double d = CastRay(extent_, origin, pose.yaw, horizon, is_obstacle);
    if (d < horizon) nearest = std::min(nearest, d);
  }
  if (!std::isfinite(nearest)) return nearest;
  return std::max(0.0, nearest - spec_.radius - params_.obstacle_stop_margin);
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

bool RobotStack::PathAheadBlockedOnMap() const {
  const std::vector<Point2>& path = follower_.path();
  const double res = extent_.resolution();
  const int r = static_cast<int>(std::ceil(spec_.radius / res));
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
  if (forced || periodic) {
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

  // Stuck: commanded to move without getting anywhere.
  if (!stuck_anchor_valid_ || Distance(position, stuck_anchor_) >= params_.stuck_radius) {
    stuck_anchor_ = position;
    stuck_anchor_valid_ = true;
    stuck_elapsed_s_ = 0.0;
  } else if (!IsZero(last_command_)) {
    stuck_elapsed_s_ += dt;
    if (stuck_elapsed_s_ >= params_.stuck_timeout) {
      EndGoal(GoalStatus::kBlocked);
      return {};
    }
  }

  last_command_ = follower_.ComputeCommand(pose, last_command_, dt, ClearDistanceAhead(pose));
  return last_command_;
}

}  // namespace vorex
