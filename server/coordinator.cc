#include "server/coordinator.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <span>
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

// The cells of "map" inside "box" as an occupancy grid of their own (its geometry the box's).
OccupancyGrid CropOf(const LogOddsMap& map, CellBox box) {
  const GridGeometry& g = map.geometry();
  box = g.Clip(box);
  const GridGeometry sub(
      g.resolution(),
      {g.origin().x + box.x0 * g.resolution(), g.origin().y + box.y0 * g.resolution()},
      {std::max(0, box.x1 - box.x0), std::max(0, box.y1 - box.y0)});
  OccupancyGrid grid(sub);
  for (int y = box.y0; y < box.y1; ++y) {
    for (int x = box.x0; x < box.x1; ++x) grid.Set({x - box.x0, y - box.y0}, map.ValueAt({x, y}));
  }
  return grid;
}

// The box of "geometry" a scan at "pose" can touch (Integrate's reach).
CellBox TouchedBy(const GridGeometry& geometry, const Pose2& pose, const LaserScan& scan) {
  return std::isfinite(scan.range_max)
             ? geometry.BoxAround(pose.position(), scan.range_max + geometry.resolution())
             : CellBox{0, 0, geometry.width(), geometry.height()};
}

// The box of a reference map to register "local_box" (a box of a map of the same resolution)
// against: "known" grown by the local box's half-diagonal, so that every pose at which the two
// overlap at all puts the local map's centroid inside it (RegisterMaps searches only those).
CellBox SearchBox(const CellBox& known, const CellBox& local_box) {
  const int half = static_cast<int>(
      std::ceil(0.5 * std::hypot(local_box.x1 - local_box.x0, local_box.y1 - local_box.y0)));
  return known.Grown(half + 1);
}

bool Moved(const Pose2& a, const Pose2& b, double translation, double rotation) {
  return Distance(a.position(), b.position()) > translation ||
         std::abs(NormalizeAngle(a.yaw - b.yaw)) > rotation;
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

std::optional<Coordinator::OdomPoses> Coordinator::odom_poses(RobotId id) const {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + ToString(id));
  const Robot& robot = it->second;
  if (!robot.odom) return std::nullopt;
  return OdomPoses{robot.first_odom_pose.value_or(Pose2{}), robot.odom_pose};
}

RobotId Coordinator::Register(const RobotHello& hello) {
  const RobotId id(next_id_++);
  Robot robot;
  robot.id = id;
  robot.name = hello.name;
  robot.spec = hello.spec;
  robot.pose = hello.start_pose.value_or(Pose2{});
  if (!hello.start_pose) {
    robot.odom = true;
    has_odom_robots_ = true;
    const bool map_defined = std::any_of(robots_.begin(), robots_.end(), [](const auto& r) {
      return !r.second.odom || r.second.defines_map;
    });
    if (!map_defined) {
      robot.defines_map = true;
      robot.alignment = {true, Pose2{}, 1.0, 1.0, 1, 0.0};
      robot.alignment_reason = "defines map";
      alignment_log_.emplace_back(id, robot.alignment);
    } else {
      robot.alignment_reason = "not aligned yet: no scan";
      if (!base_) {
        base_ = merged_;  // so far only robots of certain frames have merged
        base_box_ = merged_box_;
      }
    }
  }
  robots_.emplace(id, std::move(robot));
  return id;
}

OdomAlignment Coordinator::alignment(RobotId id) const {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + ToString(id));
  return it->second.alignment;
}

std::string Coordinator::alignment_reason(RobotId id) const {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + ToString(id));
  return it->second.alignment_reason;
}

void Coordinator::IntegrateMerged(const Pose2& pose, const LaserScan& scan) {
  merged_.Integrate(pose, scan);
  // Integrate touches only cells within the beams' reach of the sensor (range_max, plus the
  // 1 %-of-a-cell push of a hit, within one cell).
  merged_box_ = merged_box_.Union(TouchedBy(merged_.geometry(), pose, scan));
}

void Coordinator::Observe(RobotId id, double stamp_s, const Pose2& pose, const LaserScan& scan) {
  Robot& robot = Get(id);
  if (first_stamp_s_ < 0.0) first_stamp_s_ = stamp_s;
  robot.last_scan = scan;
  robot.has_scan = true;
  robot.last_stamp_s = stamp_s;
  if (robot.odom) {
    robot.odom_pose = pose;
    if (!robot.first_odom_pose) robot.first_odom_pose = pose;
  }
  if (!robot.odom || robot.defines_map) {
    robot.pose = pose;
    IntegrateMerged(pose, scan);
    if (base_) {
      base_->Integrate(pose, scan);
      base_box_ = base_box_.Union(TouchedBy(base_->geometry(), pose, scan));
      if (config_.alignment.witness_scans > 0) {
        witnesses_.push_back({stamp_s, pose, scan});
        while (!witnesses_.empty() &&
               witnesses_.front().stamp_s < stamp_s - config_.alignment.witness_window_s) {
          witnesses_.pop_front();
        }
      }
    }
    return;
  }
  robot.scan_log.push_back({stamp_s, pose, scan});
  if (!robot.solo) {
    // Its own map: the merged map's size, centred where the robot first saw from.
    const GridGeometry& g = merged_.geometry();
    CoordinatorConfig own = config_;
    own.map_geometry = GridGeometry(
        g.resolution(),
        {pose.x - 0.5 * g.width() * g.resolution(), pose.y - 0.5 * g.height() * g.resolution()},
        g.size());
    own.seed = config_.seed + 7919ULL * static_cast<uint64_t>(id.value + 1);
    own.done_known_share.reset();
    robot.solo = std::make_unique<Coordinator>(
        own, MakeStrategy(std::string(strategy_->Name()), StrategyOptions{config_.policy}));
    robot.solo_id = robot.solo->Register(RobotHello{robot.name, robot.spec, pose});
  }
  robot.solo->Observe(robot.solo_id, stamp_s, pose, scan);
  robot.own_box = robot.own_box.Union(TouchedBy(robot.solo->merged_map().geometry(), pose, scan));
  if (robot.alignment.aligned) {
    robot.pose = Compose(robot.alignment.map_from_odom, pose);
    IntegrateMerged(robot.pose, scan);
  }
}

void Coordinator::SetAlignment(Robot& robot, const RegistrationResult& match, const char* reason) {
  robot.alignment = {true,
                     match.transform,
                     match.score,
                     match.agreement,
                     robot.alignment.revision + 1,
                     robot.last_stamp_s};
  robot.alignment_reason = reason;
  alignment_log_.emplace_back(robot.id, robot.alignment);
}

void Coordinator::MergeOwnScans(Robot& robot) {
  for (const Robot::LoggedScan& logged : robot.scan_log) {
    IntegrateMerged(Compose(robot.alignment.map_from_odom, logged.pose), logged.scan);
  }
  robot.pose = Compose(robot.alignment.map_from_odom, robot.odom_pose);
}

void Coordinator::UndoMerge(Robot& robot, const std::string& why) {
  robot.alignment.aligned = false;
  robot.alignment.map_from_odom = {};
  ++robot.alignment.revision;
  robot.alignment.stamp_s = robot.last_stamp_s;
  robot.alignment_reason = "undone: " + why;
  alignment_log_.emplace_back(robot.id, robot.alignment);
  robot.seen_at.clear();
  robot.known_at_attempt = robot.solo ? robot.solo->merged_map().CountKnown() : 0;
  robot.goal.reset();
  ++merges_undone_;
  // The merged map again: the certain frames' map, and the scans of every robot still aligned
  // by registration.
  merged_ = *base_;
  merged_box_ = base_box_;
  for (auto& [other_id, other] : robots_) {
    if (other.odom && !other.defines_map && other.alignment.aligned) MergeOwnScans(other);
  }
  has_costmap_ = false;
  components_.reset();
  dirty_ = {};
}

Coordinator::WitnessCount Coordinator::witnesses(RobotId id, const Pose2& map_from_odom) const {
  const auto it = robots_.find(id);
  if (it == robots_.end()) throw std::out_of_range("unknown robot id " + ToString(id));
  if (!it->second.odom || it->second.defines_map) return {};
  return Witnessed(it->second, map_from_odom);
}

Coordinator::WitnessCount Coordinator::Witnessed(const Robot& robot,
                                                 const Pose2& map_from_odom) const {
  const AlignmentParams& params = config_.alignment;
  const std::vector<Robot::LoggedScan>& log = robot.scan_log;
  WitnessCount count;
  if (params.witness_scans <= 0 || log.empty()) return count;
  const double radius = robot.spec.radius;
  for (const Witness& w : witnesses_) {
    // Where the robot was at the witness's stamp, in its odom frame: its scan pose of that
    // stamp, or between the two around it (linearly, when at most witness_gap_s apart), or the
    // nearest within witness_time_s when there is only one side.
    const auto after = std::ranges::lower_bound(log, w.stamp_s, {}, &Robot::LoggedScan::stamp_s);
    const auto k = static_cast<size_t>(after - log.begin());
    std::optional<Point2> odom;
    if (k < log.size() && log[k].stamp_s == w.stamp_s) {
      odom = log[k].pose.position();
    } else if (k > 0 && k < log.size() &&
               log[k].stamp_s - log[k - 1].stamp_s <= params.witness_gap_s) {
      const double f = (w.stamp_s - log[k - 1].stamp_s) / (log[k].stamp_s - log[k - 1].stamp_s);
      const Point2 a = log[k - 1].pose.position();
      const Point2 b = log[k].pose.position();
      odom = Point2{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)};
    } else if (k > 0 && k == log.size() &&
               w.stamp_s - log[k - 1].stamp_s <= params.witness_time_s) {
      odom = log[k - 1].pose.position();
    } else if (k == 0 && log[0].stamp_s - w.stamp_s <= params.witness_time_s) {
      odom = log[0].pose.position();
    }
    if (!odom) continue;
    const Point2 p = Apply(map_from_odom, *odom);
    const double dx = p.x - w.pose.x, dy = p.y - w.pose.y;
    const double d = std::hypot(dx, dy);
    const LaserScan& scan = w.scan;
    // The robot was within witness_tolerance_m of "p" (odometry drifts, an estimate is a few
    // centimetres off): a disc of radius "reach" around it.
    const double reach = radius + params.witness_tolerance_m;
    const double far_side = d + reach + params.witness_margin_m;
    if (d < reach + 2.0 * radius || !(far_side < scan.range_max) || scan.ranges.empty() ||
        !(std::abs(scan.angle_increment) > 0.0)) {
      continue;
    }
    // By ascending angle (a LiDAR may number its beams clockwise): "v" counts |angle_increment|
    // steps from the smallest beam angle; "each(half, f)" calls f(range) for every valid beam
    // within "half" of the bearing to "p" until f returns false.
    const auto n = static_cast<int64_t>(scan.ranges.size());
    const double step = std::abs(scan.angle_increment);
    const bool clockwise = scan.angle_increment < 0.0;
    const double lowest = clockwise
                              ? scan.angle_min + static_cast<double>(n - 1) * scan.angle_increment
                              : scan.angle_min;
    const double turn = 2.0 * std::numbers::pi;
    const bool full_turn = static_cast<double>(n) * step >= turn - 1e-6;
    const double bearing = std::atan2(dy, dx) - w.pose.yaw;
    const auto each = [&](double half, const auto& f) {
      double start = std::fmod(bearing - half - lowest, turn);  // [0, 2 pi)
      if (start < 0.0) start += turn;
      const auto look = [&](int64_t v) {
        if (full_turn) v = ((v % n) + n) % n;
        if (v < 0 || v >= n) return true;
        const double r = scan.ranges[static_cast<size_t>(clockwise ? n - 1 - v : v)];
        if (std::isnan(r) || r < scan.range_min) return true;
        return f(r);
      };
      const auto v0 = static_cast<int64_t>(std::ceil(start / step));
      const auto v1 = static_cast<int64_t>(std::floor((start + 2.0 * half) / step));
      bool going = true;
      for (int64_t v = v0; v <= v1 && going; ++v) going = look(v);
      // A window across the lowest angle: its far part is at the scan's first beams.
      if (!full_turn && start + 2.0 * half >= turn) {
        const auto v2 = static_cast<int64_t>(std::floor((start + 2.0 * half - turn) / step));
        for (int64_t v = 0; v <= v2 && going; ++v) going = look(v);
      }
    };
    // Unseen: every beam across the whole disc ran on past its far side (none stopped on or
    // before it, where the robot could have been), at least two.
    int through = 0;
    bool blocked = false;
    each(std::asin(reach / d), [&](double r) {
      if (r >= far_side) {
        ++through;
        return true;
      }
      blocked = true;
      return false;
    });
    // Seen: a beam through the core of its disc (half its radius around "p") ended on it.
    bool seen = false;
    each(std::asin(0.5 * radius / d), [&](double r) {
      if (r >= d - radius - params.witness_margin_m && r < d + radius + params.witness_margin_m) {
        seen = true;
        return false;
      }
      return true;
    });
    if (!blocked && through >= 2) ++count.unseen;
    if (seen && std::none_of(count.seen_at.begin(), count.seen_at.end(), [&](Point2 q) {
          return Distance(q, *odom) < params.witness_spacing_m;
        })) {
      count.seen_at.push_back(*odom);
      ++count.seen;
    }
  }
  return count;
}

void Coordinator::UpdateAlignments() {
  const double cell_area = merged_.geometry().resolution() * merged_.geometry().resolution();
  const AlignmentParams& params = config_.alignment;
  for (auto& [id, robot] : robots_) {
    if (!robot.active || !robot.odom || robot.defines_map || !robot.solo) continue;
    const int64_t known = robot.solo->merged_map().CountKnown();
    if (!robot.alignment.aligned) {
      if (static_cast<double>(known - robot.known_at_attempt) * cell_area <
              params.attempt_every_m2 ||
          merged_box_.empty()) {
        continue;
      }
      robot.known_at_attempt = known;
      const RegistrationResult result =
          RegisterMaps(CropOf(merged_, SearchBox(merged_box_, robot.own_box)),
                       CropOf(robot.solo->merged_map(), robot.own_box), params.registration);
      if (!result.accepted) {
        robot.alignment_reason = result.reason;
        robot.candidate.reset();
        continue;
      }
      if (!robot.candidate || Moved(result.transform, *robot.candidate, params.confirm_translation,
                                    params.confirm_rotation)) {
        robot.candidate = result.transform;
        robot.confirmations = 0;
        robot.alignment_reason = "matched once: waiting for the next registration to confirm it";
        continue;
      }
      if (++robot.confirmations < params.confirmations) {
        robot.candidate = result.transform;
        robot.alignment_reason = "matched " + std::to_string(robot.confirmations + 1) +
                                 " times: waiting for more registrations to confirm it";
        continue;
      }
      robot.candidate.reset();
      if (const int unseen = Witnessed(robot, result.transform).unseen;
          unseen >= params.witness_scans && params.witness_scans > 0) {
        robot.alignment_reason = "refused: " + std::to_string(unseen) +
                                 " scans of other robots saw through where it would have been";
        continue;
      }
      SetAlignment(robot, result, "matched");
      robot.known_at_verify = known;
      MergeOwnScans(robot);
      continue;
    }
    if (static_cast<double>(known - robot.known_at_verify) * cell_area < params.verify_every_m2 ||
        base_box_.empty()) {
      continue;
    }
    robot.known_at_verify = known;
    const WitnessCount witnessed = Witnessed(robot, robot.alignment.map_from_odom);
    if (witnessed.unseen >= params.witness_scans && params.witness_scans > 0) {
      UndoMerge(robot, std::to_string(witnessed.unseen) +
                           " scans of other robots saw through where it would have been");
      continue;
    }
    for (const Point2& q : witnessed.seen_at) {
      if (std::none_of(robot.seen_at.begin(), robot.seen_at.end(),
                       [&](Point2 o) { return Distance(o, q) < params.witness_spacing_m; })) {
        robot.seen_at.push_back(q);
      }
    }
    const OccupancyGrid certain = CropOf(*base_, SearchBox(base_box_, robot.own_box));
    const OccupancyGrid own = CropOf(robot.solo->merged_map(), robot.own_box);
    const RegistrationResult refined =
        RefineRegistration(certain, own, robot.alignment.map_from_odom, params.registration);
    if (refined.overlap_cells >= params.registration.min_overlap_cells &&
        refined.agreement < params.keep_agreement) {
      char why[160];
      std::snprintf(why, sizeof why, "%.1f %% of %lld cells known in both agree, below %.1f %%",
                    100.0 * refined.agreement, static_cast<long long>(refined.overlap_cells),
                    100.0 * params.keep_agreement);
      UndoMerge(robot, why);
      continue;
    }
    // A new estimate only for a clearly better match: on a partial overlap the best pose of the
    // window wanders by a cell or two without any drift.
    if (refined.accepted && refined.score >= params.update_gain * refined.best_search_score &&
        Moved(refined.transform, robot.alignment.map_from_odom, params.update_translation,
              params.update_rotation)) {
      SetAlignment(robot, refined, "refined");
    }
    // A match of rooms alike can hold until the certain frames' map reaches the rooms the robot
    // really saw: the global search again, against that map alone, and a distinct pose that
    // scores better, found twice in a row, replaces the estimate.
    if (static_cast<double>(known - robot.known_at_recheck) * cell_area < params.recheck_every_m2) {
      continue;
    }
    robot.known_at_recheck = known;
    const RegistrationResult global = RegisterMaps(certain, own, params.registration);
    if (global.reason.rfind("ambiguous", 0) == 0) {
      // Rooms alike, both in the certain map now: kept only when the other robots' scans saw
      // the robot where the estimate puts it, at witness_scans places, and never saw through
      // it (witnesses; AlignmentParams).
      if (params.witness_scans <= 0 || witnessed.unseen > 0 ||
          static_cast<int>(robot.seen_at.size()) < params.witness_scans) {
        UndoMerge(robot, "no longer unique: " + global.reason);
        continue;
      }
    }
    if (!global.accepted || global.score <= refined.score ||
        !Moved(global.transform, robot.alignment.map_from_odom, params.confirm_translation,
               params.confirm_rotation)) {
      robot.candidate.reset();
      continue;
    }
    if (!robot.candidate || Moved(global.transform, *robot.candidate, params.confirm_translation,
                                  params.confirm_rotation)) {
      robot.candidate = global.transform;
      continue;
    }
    robot.candidate.reset();
    if (params.witness_scans > 0 &&
        Witnessed(robot, global.transform).unseen >= params.witness_scans) {
      continue;  // the better pose elsewhere is contradicted by what the others saw
    }
    UndoMerge(robot, "matched elsewhere");
    SetAlignment(robot, global, "matched elsewhere");
    robot.known_at_attempt = known;
    MergeOwnScans(robot);
  }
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
  if (has_odom_robots_) UpdateAlignments();

  std::vector<RobotId> in_map;
  for (RobotId id : ids) {
    if (InMap(Get(id))) in_map.push_back(id);
  }
  std::vector<GoalReply> map_replies;
  std::vector<AnsweredDecision> map_records;
  if (!in_map.empty() || ids.empty()) {
    DecideInMap(in_map, stamp_s, map_replies, map_records);
  }

  std::vector<GoalReply> replies;
  replies.reserve(ids.size());
  size_t next_map = 0;
  for (RobotId id : ids) {
    Robot& robot = Get(id);
    GoalReply reply;
    AnsweredDecision record;
    if (InMap(robot)) {
      reply = map_replies[next_map];
      record = std::move(map_records[next_map]);
      ++next_map;
      robot.goal_in_odom = false;
      if (robot.odom && reply.target) {
        reply.odom_target = Apply(Inverse(robot.alignment.map_from_odom), *reply.target);
      }
    } else {
      // Not aligned: decided on its own map, in its odom frame.
      const std::array<RobotId, 1> solo_ids{robot.solo_id};
      GoalReply own{id, 0, std::nullopt, NoTargetReason::kNoFrontier};
      if (robot.solo) {
        own = robot.solo->RequestGoals(solo_ids, stamp_s).front();
        record = robot.solo->decisions().back();
      } else {
        record.no_target = NoTargetReason::kNoFrontier;  // no scan yet: nothing to decide on
        record.pose = robot.odom_pose;
      }
      record.robot = id;
      record.stamp_s = stamp_s;
      record.frame = GoalFrame::kOdom;
      reply.robot = id;
      reply.target = own.target;
      reply.no_target = own.no_target;
      reply.frame = GoalFrame::kOdom;
      reply.odom_target = own.target;
      robot.goal_in_odom = true;
      robot.goal.reset();
      if (reply.target) {
        ++robot.goals_issued;
        step_ = std::max(step_, robot.goals_issued);
      }
      record.outcome = reply.target ? GoalStatus::kActive : GoalStatus::kUnreachable;
    }
    reply.step = ++robot.answers;
    record.step = reply.step;
    robot.open_decision = reply.target ? static_cast<int>(decisions_.size()) : -1;
    decisions_.push_back(std::move(record));
    replies.push_back(reply);
  }
  return replies;
}

void Coordinator::DecideInMap(std::span<const RobotId> ids, double stamp_s,
                              std::vector<GoalReply>& replies,
                              std::vector<AnsweredDecision>& records) {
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
  // Only the cells whose value changed since the last decision (LogOddsMap::TakeChangedBox).
  dirty_ = dirty_.Union(merged_.TakeChangedBox());
  bool changed = false;
  if (!has_costmap_ || !SameInflation(inflation, decision_inflation_)) {
    map_ = merged_.ToOccupancyGrid();
    costmap_ = InflateObstacles(map_, inflation);
    decision_inflation_ = inflation;
    has_costmap_ = true;
    changed = true;
  } else if (!dirty_.empty()) {
    merged_.RefreshOccupancyGrid(map_, dirty_);
    costmap_.Reinflate(map_, inflation, dirty_);
    changed = true;
  }
  dirty_ = {};
  if (!components_) {
    components_ = std::make_unique<TraversableComponents>(costmap_, ExplorationPlanOptions());
  } else if (changed) {
    components_->Reset(costmap_);
  }
  const OccupancyGrid& map = map_;
  const Costmap& costmap = costmap_;

  std::vector<RobotView> views;
  for (const auto& [id, robot] : robots_) {
    if (!robot.active || !InMap(robot)) continue;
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

  replies.reserve(ids.size());
  records.reserve(ids.size());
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
    step_ = std::max(step_, robot.goals_issued);
    g.stamp_s = stamp_s;
    g.outcome = reply.target ? GoalStatus::kActive : GoalStatus::kUnreachable;
    records.push_back(std::move(g));
    replies.push_back(reply);
  }
}

void Coordinator::ReportOutcome(RobotId id, GoalStatus status, double stamp_s) {
  Robot& robot = Get(id);
  if (robot.goal_in_odom && robot.solo) robot.solo->ReportOutcome(robot.solo_id, status, stamp_s);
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
  if (robot.solo) robot.solo->Leave(robot.solo_id);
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

namespace {

// LogOddsCells.log_odds_planes (proto/episode_state.proto): byte k of value i, little-endian,
// at k * n + i.
std::string SplitBytePlanes(std::span<const float> values) {
  const size_t n = values.size();
  std::string planes(4 * n, '\0');
  char* const out = planes.data();
  for (size_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, &values[i], sizeof(bits));
    out[i] = static_cast<char>(bits & 0xFFu);
    out[n + i] = static_cast<char>((bits >> 8) & 0xFFu);
    out[2 * n + i] = static_cast<char>((bits >> 16) & 0xFFu);
    out[3 * n + i] = static_cast<char>(bits >> 24);
  }
  return planes;
}

std::vector<float> JoinBytePlanes(std::string_view planes) {
  const size_t n = planes.size() / 4;
  const auto* const in = reinterpret_cast<const unsigned char*>(planes.data());
  std::vector<float> values(n);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t bits = uint32_t{in[i]} | uint32_t{in[n + i]} << 8 |
                          uint32_t{in[2 * n + i]} << 16 | uint32_t{in[3 * n + i]} << 24;
    std::memcpy(&values[i], &bits, sizeof(bits));
  }
  return values;
}

}  // namespace

void Coordinator::SaveMap(state::LogOddsCells& out) const {
  *out.mutable_geometry() = wire::ToWire(merged_.geometry());
  out.set_log_odds_planes(SplitBytePlanes(merged_.log_odds()));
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
    robot.id = id;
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
    if (map->log_odds_planes().size() % 4 != 0) {
      throw std::invalid_argument(
          "map.log_odds_planes: " + std::to_string(map->log_odds_planes().size()) +
          " bytes, not 4 per cell");
    }
    std::vector<float> log_odds =
        map->log_odds_planes().empty()
            ? std::vector<float>(map->log_odds().begin(), map->log_odds().end())
            : JoinBytePlanes(map->log_odds_planes());
    merged_ = LogOddsMap::FromCells(geometry, config_.log_odds, std::move(log_odds),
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
