#include "sim/episode_runner.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <span>
#include <utility>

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
    case EpisodeEnd::kDone:
      return "done";
    case EpisodeEnd::kStopped:
      return "stopped";
    case EpisodeEnd::kReturnedHome:
      return "returned_home";
  }
  return "unknown";
}

std::string_view ToString(Schedule schedule) {
  return schedule == Schedule::kSync ? "sync" : "async";
}

Pose2 InitialOdomPose(uint64_t seed, int index) {
  std::mt19937_64 rng(seed * 7777777ULL + 31ULL * static_cast<uint64_t>(index) + 5ULL);
  std::uniform_real_distribution<double> offset(-2.0, 2.0);
  std::uniform_real_distribution<double> turn(-std::numbers::pi, std::numbers::pi);
  const double x = offset(rng), y = offset(rng);
  return {x, y, turn(rng)};
}

GridGeometry UnknownStartMapGeometry(const GridGeometry& world, uint64_t seed) {
  const double diagonal =
      std::hypot(world.width() * world.resolution(), world.height() * world.resolution());
  const int side = static_cast<int>(std::ceil((2.0 * diagonal + 2.0) / world.resolution()));
  const Pose2 start = InitialOdomPose(seed, 0);
  const double half = 0.5 * side * world.resolution();
  return GridGeometry(world.resolution(), {start.x - half, start.y - half}, {side, side});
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
  int targets = 0;                                   // goals with a target it was given
  NoTargetReason no_target = NoTargetReason::kNone;  // of its last answer
  // EpisodeConfig::unknown_start: what its odometry reads, the true pose it last integrated,
  // its odometry's errors (a distance factor, a heading drift per metre), the last estimate.
  Pose2 odom{};
  Pose2 odom_true{};
  double odom_scale = 1.0;
  double odom_turn_per_m = 0.0;
  int alignment_revision = 0;
  // world <- odom now: where a point its odometry names lies in the world.
  Pose2 WorldFromOdom() const { return Compose(body.pose(), Inverse(odom)); }
};

// How an episode ends when no robot got a target: the service's own reason when every robot
// was answered the same one of the reasons that end an episode (stopped wins over the rest:
// once stopped, nothing follows), no_frontier otherwise.
EpisodeEnd EndWithoutTargets(std::span<const SimRobot> robots) {
  const auto all = [&](auto pred) { return std::all_of(robots.begin(), robots.end(), pred); };
  const auto any = [&](NoTargetReason reason) {
    return std::any_of(robots.begin(), robots.end(),
                       [&](const SimRobot& r) { return r.no_target == reason; });
  };
  if (any(NoTargetReason::kStopped)) return EpisodeEnd::kStopped;
  // A robot that could not get home is answered no_frontier beside the others' returned_home.
  if (any(NoTargetReason::kReturnedHome) && all([](const SimRobot& r) {
        return r.no_target == NoTargetReason::kReturnedHome ||
               r.no_target == NoTargetReason::kNoFrontier;
      })) {
    return EpisodeEnd::kReturnedHome;
  }
  if (all([](const SimRobot& r) { return r.no_target == NoTargetReason::kDone; })) {
    return EpisodeEnd::kDone;
  }
  return EpisodeEnd::kNoFrontier;
}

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

// One episode, step by step: Scan (the LiDAR and integration), Assign (a decision request),
// Tick (control, physics and goal outcomes) and Finish (the result). Each step is a member
// function of its own so that a profile attributes the episode's time to them one by one.
class Episode {
 public:
  Episode(const World& world, const EpisodeConfig& config, DecisionService& service);

  // Runs the episode to its end and returns the result; call once.
  EpisodeResult Run();

 private:
  // The discs of every robot but "self", for the LiDAR and collisions.
  std::span<const Disc> DiscsExcept(size_t self);
  // Scans every robot whose motion filter passes (or all, when "force").
  [[gnu::noinline]] void Scan(bool force);
  // Gives goals to "which" (indices into robots_); returns how many got one.
  [[gnu::noinline]] int Assign(const std::vector<size_t>& which);
  // One control tick: drives the robots, samples tracks, scans, collects goal outcomes.
  [[gnu::noinline]] void Tick();
  // Fills in the result's totals, tracks and the union of the robots' maps.
  [[gnu::noinline]] EpisodeResult Finish(EpisodeEnd end);
  // EpisodeConfig::unknown_start: the service's new alignment estimates, against the truth.
  void TrackAlignments();
  // EpisodeConfig::unknown_start: the robot's odometry after its body moved.
  void UpdateOdometry(SimRobot& r);
  bool TargetReached() const { return metrics_.coverage() >= config_.target_coverage; }
  bool StepsCapped() const { return config_.max_steps && step_ >= *config_.max_steps; }

  const World& world_;
  const EpisodeConfig& config_;
  DecisionService& service_;
  std::chrono::steady_clock::time_point wall_start_;
  EpisodeResult result_;
  std::vector<Pose2> starts_;
  ExplorableArea explorable_;
  MetricTracker metrics_;
  std::vector<SimRobot> robots_;
  std::vector<Disc> others_;  // DiscsExcept's buffer
  double now_ = 0.0;          // [s] simulated
  int step_ = 0;              // the most targets any robot was given
  int64_t tick_ = 0;
  int scan_every_ = 1;   // ticks per LiDAR period
  int track_every_ = 1;  // ticks per track sample
  bool retry_idle_ = false;
};

std::vector<Point2> PositionsOf(const std::vector<Pose2>& poses) {
  std::vector<Point2> points;
  for (const Pose2& p : poses) points.push_back(p.position());
  return points;
}

Episode::Episode(const World& world, const EpisodeConfig& config, DecisionService& service)
    : world_(world),
      config_(config),
      service_(service),
      wall_start_(std::chrono::steady_clock::now()),
      starts_(world.SampleStarts(config.robots, config.spec.radius, config.seed,
                                 config.start_spread_m)),
      explorable_(world.truth(), PositionsOf(starts_)),
      metrics_(explorable_) {
  result_.world = world.name();
  result_.robots = config.robots;
  result_.seed = config.seed;

  const std::vector<Pose2>& starts = starts_;
  RobotStackParams stack_params;
  stack_params.track_newly_known = true;
  robots_.reserve(starts.size());
  for (size_t i = 0; i < starts.size(); ++i) {
    RobotHello hello{"robot" + std::to_string(i), config.spec, starts[i]};
    if (config.unknown_start) hello.start_pose.reset();
    const RobotId id = service.Register(hello);
    robots_.push_back(SimRobot{id, DiffDriveBody(config.spec, starts[i]),
                               RobotStack(world.geometry(), config.spec, stack_params),
                               std::mt19937_64(config.seed * 1000003ULL + i), starts[i], -1e9,
                               false, false, RobotTrack{hello.name, {}, {}, {}, 0.0}});
    robots_.back().track.poses.push_back(starts[i]);
    if (config.unknown_start) {
      SimRobot& r = robots_.back();
      r.odom = InitialOdomPose(config.seed, static_cast<int>(i));
      r.odom_true = starts[i];
      std::mt19937_64 drift(config.seed * 4099ULL + 17ULL * i + 3ULL);
      std::normal_distribution<double> normal(0.0, 1.0);
      r.odom_scale = 1.0 + config.odom_drift * normal(drift);
      r.odom_turn_per_m = 0.1 * config.odom_drift * normal(drift);
    }
  }
  scan_every_ =
      std::max(1, static_cast<int>(std::lround(config.scan_period_s / config.control_period_s)));
  track_every_ = std::max(1, static_cast<int>(std::lround(0.5 / config.control_period_s)));
}

std::span<const Disc> Episode::DiscsExcept(size_t self) {
  others_.clear();
  for (size_t j = 0; j < robots_.size(); ++j) {
    if (j != self) others_.push_back({robots_[j].body.pose().position(), config_.spec.radius});
  }
  return std::span<const Disc>(others_);
}

void Episode::Scan(bool force) {
  for (size_t i = 0; i < robots_.size(); ++i) {
    SimRobot& r = robots_[i];
    const Pose2 pose = r.body.pose();
    const bool moved =
        Distance(pose.position(), r.last_scan_pose.position()) >= config_.scan_min_travel_m ||
        std::abs(NormalizeAngle(pose.yaw - r.last_scan_pose.yaw)) >= config_.scan_min_turn_rad;
    if (!force && !moved && now_ - r.last_scan_s < config_.scan_max_interval_s) continue;
    const LaserScan scan = SimulateScan(world_, pose, config_.spec.lidar, DiscsExcept(i), r.rng);
    r.stack.IntegrateScan(pose, scan);
    metrics_.Add(r.stack.TakeNewlyKnownCells());
    service_.Observe(r.id, now_, config_.unknown_start ? r.odom : pose, scan);
    r.last_scan_pose = pose;
    r.last_scan_s = now_;
    ++result_.scans;
  }
}

int Episode::Assign(const std::vector<size_t>& which) {
  std::vector<RobotId> ids;
  for (size_t i : which) ids.push_back(robots_[i].id);
  const std::vector<GoalReply> replies = service_.RequestGoals(ids, now_);
  int given = 0;
  for (size_t k = 0; k < which.size(); ++k) {
    SimRobot& r = robots_[which[k]];
    if (replies[k].target) {
      step_ = std::max(step_, ++r.targets);
      // An odom robot drives to its goal as its odometry names it.
      const Point2 target =
          config_.unknown_start
              ? Apply(r.WorldFromOdom(), replies[k].odom_target.value_or(*replies[k].target))
              : *replies[k].target;
      r.stack.SetGoal(target, now_);
      r.has_goal = true;
      r.idle = false;
      r.track.goals.push_back(target);
      ++given;
    } else {
      r.has_goal = false;
      r.idle = true;
    }
    r.no_target = replies[k].no_target;
  }
  if (config_.unknown_start) TrackAlignments();
  return given;
}

void Episode::TrackAlignments() {
  const Pose2 world_from_map = robots_.front().WorldFromOdom();  // robot 0 defines "map"
  for (SimRobot& r : robots_) {
    const OdomAlignment a = service_.alignment(r.id);
    if (a.revision == r.alignment_revision) continue;
    r.alignment_revision = a.revision;
    AlignmentTrack& t = r.track.alignment;
    ++t.revisions;
    if (!a.aligned) {
      if (t.aligned_at_end) ++t.undone;
      t.aligned_at_end = false;
      continue;
    }
    if (!t.aligned_s) t.aligned_s = now_;
    t.aligned_at_end = true;
    const Pose2 truth = Compose(Inverse(world_from_map), r.WorldFromOdom());  // map <- odom
    const Pose2 estimated = Compose(a.map_from_odom, r.odom);
    const Pose2 actual = Compose(truth, r.odom);
    t.error_m = Distance(estimated.position(), actual.position());
    t.error_rad = std::abs(NormalizeAngle(estimated.yaw - actual.yaw));
    if (t.error_m > 0.5 || t.error_rad > 5.0 * std::numbers::pi / 180.0) ++t.wrong;
  }
}

void Episode::UpdateOdometry(SimRobot& r) {
  const Pose2 now = r.body.pose();
  const Pose2 step = Compose(Inverse(r.odom_true), now);  // in the robot's frame
  const double distance = std::hypot(step.x, step.y);
  r.odom = Compose(r.odom, Pose2{r.odom_scale * step.x, r.odom_scale * step.y,
                                 step.yaw + r.odom_turn_per_m * distance});
  r.odom_true = now;
}

void Episode::Tick() {
  const double dt = config_.control_period_s;
  for (size_t i = 0; i < robots_.size(); ++i) {
    SimRobot& r = robots_[i];
    if (!r.has_goal) continue;
    const VelocityCommand cmd = r.stack.Update(r.body.pose(), now_, dt);
    const StepResult moved = r.body.Step(cmd, dt, world_, DiscsExcept(i));
    r.track.path_m += moved.distance;
    if (config_.unknown_start) UpdateOdometry(r);
  }
  now_ += dt;
  ++tick_;
  if (tick_ % track_every_ == 0) {
    for (SimRobot& r : robots_) r.track.poses.push_back(r.body.pose());
  }
  if (tick_ % scan_every_ == 0) Scan(/*force=*/false);
  // Goal outcomes.
  for (SimRobot& r : robots_) {
    if (!r.has_goal) continue;
    const GoalStatus status = r.stack.status();
    if (status == GoalStatus::kActive) continue;
    r.has_goal = false;
    r.track.outcomes.push_back(status);
    service_.ReportOutcome(r.id, status, now_);
    retry_idle_ = true;
  }
}

EpisodeResult Episode::Run() {
  Scan(/*force=*/true);
  EpisodeEnd end = EpisodeEnd::kTimeCap;
  bool finished = TargetReached();
  if (finished) end = EpisodeEnd::kCoverage;

  // Sync: a round starts when no robot has a goal in progress. Async: a robot asks as soon as
  // it has none; one that was told "nothing left" asks again only after another goal ended.
  int64_t explored_at_last_round = -1;
  int stalled_requests = 0;  // goal requests since the explored area last grew
  while (!finished) {
    std::vector<size_t> requesting;
    for (size_t i = 0; i < robots_.size(); ++i) {
      if (robots_[i].has_goal) continue;
      if (config_.schedule == Schedule::kAsync && robots_[i].idle && !retry_idle_) continue;
      requesting.push_back(i);
    }
    const bool round_start = config_.schedule == Schedule::kSync
                                 ? requesting.size() == robots_.size()
                                 : !requesting.empty();
    if (round_start) {
      if (StepsCapped()) {
        end = EpisodeEnd::kStepCap;
        break;
      }
      if (metrics_.explored_cells() == explored_at_last_round) {
        stalled_requests += static_cast<int>(requesting.size());
        if (stalled_requests >= config_.max_stalled_rounds * static_cast<int>(robots_.size())) {
          end = EpisodeEnd::kStalled;
          break;
        }
      } else {
        stalled_requests = 0;
        explored_at_last_round = metrics_.explored_cells();
      }
      Assign(requesting);
      retry_idle_ = false;
      const bool anyone_busy =
          std::any_of(robots_.begin(), robots_.end(), [](const SimRobot& r) { return r.has_goal; });
      if (!anyone_busy) {
        end = EndWithoutTargets(robots_);
        break;
      }
    }
    Tick();
    if (TargetReached()) {
      end = EpisodeEnd::kCoverage;
      finished = true;
    } else if (now_ >= config_.max_time_s) {
      end = EpisodeEnd::kTimeCap;
      finished = true;
    }
  }
  return Finish(end);
}

EpisodeResult Episode::Finish(EpisodeEnd end) {
  for (SimRobot& r : robots_) {
    r.track.poses.push_back(r.body.pose());
    result_.path_m += r.track.path_m;
  }
  result_.steps = step_;
  result_.time_s = now_;
  result_.coverage = metrics_.coverage();
  result_.overlap = metrics_.overlap();
  result_.success = end == EpisodeEnd::kCoverage;
  result_.end = end;
  // The union of the robots' maps: a cell known to any robot; occupied if any robot says so.
  result_.explored = OccupancyGrid(world_.geometry(), kUnknown);
  for (const SimRobot& r : robots_) {
    const OccupancyGrid m = r.stack.MapSnapshot();
    auto& out = result_.explored.mutable_data();
    for (size_t k = 0; k < out.size(); ++k) {
      const int8_t v = m.data()[k];
      if (v >= 0 && (out[k] < 0 || v > out[k])) out[k] = v;
    }
  }
  for (SimRobot& r : robots_) result_.tracks.push_back(std::move(r.track));
  result_.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  return std::move(result_);
}

}  // namespace

EpisodeResult RunEpisode(const World& world, const EpisodeConfig& config,
                         DecisionService& service) {
  return Episode(world, config, service).Run();
}

}  // namespace vorex
