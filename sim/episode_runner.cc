#include "sim/episode_runner.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <random>

#include "client/robot_stack.h"
#include "core/coverage.h"
#include "sim/kinematics.h"
#include "sim/lidar.h"

namespace vorex {

std::string_view ToString(EpisodeEnd end) {
  switch (end) {
    case EpisodeEnd::kCoverage:
      return "coverage";
    case EpisodeEnd::kStepCap:
      return "step_cap";
    case EpisodeEnd::kTimeCap:
      return "time_cap";
    case EpisodeEnd::kNoFrontier:
      return "no_frontier";
    case EpisodeEnd::kStalled:
      return "stalled";
  }
  return "unknown";
}

std::string_view ToString(Schedule schedule) {
  return schedule == Schedule::kSync ? "sync" : "async";
}

namespace {

// One simulated robot: its body in the world and the stack it runs.
struct SimRobot {
  RobotId id;
  DiffDriveBody body;
  RobotStack stack;
  std::mt19937_64 rng;
  Pose2 last_scan_pose;
  double last_scan_s = -1e9;
  bool has_goal = false;  // a goal is in progress
  bool idle = false;      // the service had nothing for it (sync: this round)
  RobotTrack track;
  int targets = 0;  // goals with a target it was given
};

// Coverage and overlap kept incrementally from the cells each robot's map newly knows.
class MetricTracker {
 public:
  explicit MetricTracker(const ExplorableArea& area)
      : area_(area), seen_by_(static_cast<size_t>(area.geometry().cell_count()), 0) {}

  void Add(const std::vector<int64_t>& newly_known) {
    const GridGeometry& g = area_.geometry();
    for (int64_t index : newly_known) {
      if (!area_.Contains(g.CellAt(index))) continue;
      uint8_t& n = seen_by_[static_cast<size_t>(index)];
      if (n == 0) ++explored_;
      if (n == 1) ++overlapping_;
      if (n < 255) ++n;
    }
  }
  int64_t explored_cells() const { return explored_; }
  double coverage() const {
    return area_.cell_count() ? static_cast<double>(explored_) / area_.cell_count() : 0.0;
  }
  double overlap() const { return explored_ ? static_cast<double>(overlapping_) / explored_ : 0.0; }

 private:
  const ExplorableArea& area_;
  std::vector<uint8_t> seen_by_;
  int64_t explored_ = 0;
  int64_t overlapping_ = 0;
};

}  // namespace

EpisodeResult RunEpisode(const World& world, const EpisodeConfig& config,
                         DecisionService& service) {
  const auto wall_start = std::chrono::steady_clock::now();
  EpisodeResult result;
  result.world = world.name();
  result.robots = config.robots;
  result.seed = config.seed;

  const std::vector<Pose2> starts =
      world.SampleStarts(config.robots, config.spec.radius, config.seed);
  std::vector<Point2> start_points;
  for (const Pose2& p : starts) start_points.push_back(p.position());
  const ExplorableArea explorable(world.truth(), start_points);
  MetricTracker metrics(explorable);

  RobotStackParams stack_params;
  stack_params.track_newly_known = true;
  std::vector<SimRobot> robots;
  robots.reserve(starts.size());
  for (size_t i = 0; i < starts.size(); ++i) {
    RobotHello hello{"robot" + std::to_string(i), config.spec, starts[i]};
    const RobotId id = service.Register(hello);
    robots.push_back(SimRobot{id, DiffDriveBody(config.spec, starts[i]),
                              RobotStack(world.geometry(), config.spec, stack_params),
                              std::mt19937_64(config.seed * 1000003ULL + i), starts[i], -1e9, false,
                              false, RobotTrack{hello.name, {}, {}, {}, 0.0}});
    robots.back().track.poses.push_back(starts[i]);
  }

  double now = 0.0;
  std::vector<Disc> others;
  auto discs_except = [&](size_t self) {
    others.clear();
    for (size_t j = 0; j < robots.size(); ++j) {
      if (j != self) others.push_back({robots[j].body.pose().position(), config.spec.radius});
    }
    return std::span<const Disc>(others);
  };
  // Scans every robot whose motion filter passes (or all, when "force").
  auto scan_robots = [&](bool force) {
    for (size_t i = 0; i < robots.size(); ++i) {
      SimRobot& r = robots[i];
      const Pose2 pose = r.body.pose();
      const bool moved =
          Distance(pose.position(), r.last_scan_pose.position()) >= config.scan_min_travel_m ||
          std::abs(NormalizeAngle(pose.yaw - r.last_scan_pose.yaw)) >= config.scan_min_turn_rad;
      if (!force && !moved && now - r.last_scan_s < config.scan_max_interval_s) continue;
      const LaserScan scan = SimulateScan(world, pose, config.spec.lidar, discs_except(i), r.rng);
      r.stack.IntegrateScan(pose, scan);
      metrics.Add(r.stack.TakeNewlyKnownCells());
      service.Observe(r.id, now, pose, scan);
      r.last_scan_pose = pose;
      r.last_scan_s = now;
      ++result.scans;
    }
  };
  auto target_reached = [&] { return metrics.coverage() >= config.target_coverage; };

  // Gives goals to "which" (indices into robots); returns how many got one.
  int step = 0;
  auto assign = [&](const std::vector<size_t>& which) {
    std::vector<RobotId> ids;
    for (size_t i : which) ids.push_back(robots[i].id);
    const std::vector<GoalReply> replies = service.RequestGoals(ids, now);
    int given = 0;
    for (size_t k = 0; k < which.size(); ++k) {
      SimRobot& r = robots[which[k]];
      if (replies[k].target) {
        step = std::max(step, ++r.targets);
        r.stack.SetGoal(*replies[k].target, now);
        r.has_goal = true;
        r.idle = false;
        r.track.goals.push_back(*replies[k].target);
        ++given;
      } else {
        r.has_goal = false;
        r.idle = true;
      }
    }
    return given;
  };

  scan_robots(/*force=*/true);
  const int scan_every =
      std::max(1, static_cast<int>(std::lround(config.scan_period_s / config.control_period_s)));
  const int track_every = std::max(1, static_cast<int>(std::lround(0.5 / config.control_period_s)));
  int64_t tick = 0;
  EpisodeEnd end = EpisodeEnd::kTimeCap;
  const double dt = config.control_period_s;

  auto steps_capped = [&] { return config.max_steps && step >= *config.max_steps; };
  bool finished = target_reached();
  if (finished) end = EpisodeEnd::kCoverage;

  // Sync: a round starts when no robot has a goal in progress. Async: a robot asks as soon as
  // it has none; one that was told "nothing left" asks again only after another goal ended.
  bool retry_idle = false;
  int64_t explored_at_last_round = -1;
  int stalled_requests = 0;  // goal requests since the explored area last grew
  while (!finished) {
    std::vector<size_t> requesting;
    for (size_t i = 0; i < robots.size(); ++i) {
      if (robots[i].has_goal) continue;
      if (config.schedule == Schedule::kAsync && robots[i].idle && !retry_idle) continue;
      requesting.push_back(i);
    }
    const bool round_start = config.schedule == Schedule::kSync ? requesting.size() == robots.size()
                                                                : !requesting.empty();
    if (round_start) {
      if (steps_capped()) {
        end = EpisodeEnd::kStepCap;
        break;
      }
      if (metrics.explored_cells() == explored_at_last_round) {
        stalled_requests += static_cast<int>(requesting.size());
        if (stalled_requests >= config.max_stalled_rounds * static_cast<int>(robots.size())) {
          end = EpisodeEnd::kStalled;
          break;
        }
      } else {
        stalled_requests = 0;
        explored_at_last_round = metrics.explored_cells();
      }
      assign(requesting);
      retry_idle = false;
      const bool anyone_busy =
          std::any_of(robots.begin(), robots.end(), [](const SimRobot& r) { return r.has_goal; });
      if (!anyone_busy) {
        end = EpisodeEnd::kNoFrontier;
        break;
      }
    }
    // Drive one tick.
    for (size_t i = 0; i < robots.size(); ++i) {
      SimRobot& r = robots[i];
      if (!r.has_goal) continue;
      const VelocityCommand cmd = r.stack.Update(r.body.pose(), now, dt);
      const StepResult moved = r.body.Step(cmd, dt, world, discs_except(i));
      r.track.path_m += moved.distance;
    }
    now += dt;
    ++tick;
    if (tick % track_every == 0) {
      for (SimRobot& r : robots) r.track.poses.push_back(r.body.pose());
    }
    if (tick % scan_every == 0) scan_robots(/*force=*/false);
    // Goal outcomes.
    for (SimRobot& r : robots) {
      if (!r.has_goal) continue;
      const GoalStatus status = r.stack.status();
      if (status == GoalStatus::kActive) continue;
      r.has_goal = false;
      r.track.outcomes.push_back(status);
      service.ReportOutcome(r.id, status, now);
      retry_idle = true;
    }
    if (target_reached()) {
      end = EpisodeEnd::kCoverage;
      finished = true;
    } else if (now >= config.max_time_s) {
      end = EpisodeEnd::kTimeCap;
      finished = true;
    }
  }

  for (SimRobot& r : robots) {
    r.track.poses.push_back(r.body.pose());
    result.path_m += r.track.path_m;
  }
  result.steps = step;
  result.time_s = now;
  result.coverage = metrics.coverage();
  result.overlap = metrics.overlap();
  result.success = end == EpisodeEnd::kCoverage;
  result.end = end;
  // The union of the robots' maps: a cell known to any robot; occupied if any robot says so.
  result.explored = OccupancyGrid(world.geometry(), kUnknown);
  for (const SimRobot& r : robots) {
    const OccupancyGrid m = r.stack.MapSnapshot();
    auto& out = result.explored.mutable_data();
    for (size_t k = 0; k < out.size(); ++k) {
      const int8_t v = m.data()[k];
      if (v >= 0 && (out[k] < 0 || v > out[k])) out[k] = v;
    }
  }
  for (SimRobot& r : robots) result.tracks.push_back(std::move(r.track));
  result.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace vorex
