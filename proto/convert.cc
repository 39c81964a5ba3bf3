#include "proto/convert.h"

#include <climits>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace vorex::wire {
namespace {

std::string Join(std::string_view parent, std::string_view child) {
  std::string path(parent);
  path += '.';
  path += child;
  return path;
}

std::string Indexed(std::string_view field, size_t index) {
  return std::string(field) + "[" + std::to_string(index) + "]";
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.9g", value);
  return text;
}

FieldError Missing(std::string field) { return {std::move(field), "missing"}; }

std::optional<FieldError> CheckFinite(double value, std::string_view field) {
  if (std::isnan(value)) return FieldError{std::string(field), "is NaN"};
  if (std::isinf(value)) return FieldError{std::string(field), "is infinite"};
  return std::nullopt;
}

// Finite and above "lower" (strictly when "strict").
std::optional<FieldError> CheckAbove(double value, double lower, bool strict,
                                     std::string_view field, std::string_view lower_name = {}) {
  if (auto error = CheckFinite(value, field)) return error;
  if (strict ? value > lower : value >= lower) return std::nullopt;
  std::string bound =
      lower_name.empty() ? Number(lower) : std::string(lower_name) + " (" + Number(lower) + ")";
  return FieldError{std::string(field), std::string(strict ? "must be > " : "must be >= ") + bound +
                                            ", got " + Number(value)};
}

std::optional<FieldError> CheckPositive(double value, std::string_view field) {
  return CheckAbove(value, 0.0, true, field);
}

std::optional<FieldError> CheckNonNegative(double value, std::string_view field) {
  return CheckAbove(value, 0.0, false, field);
}

Decoded<vorex::RobotId> RobotIdFromWire(uint32_t id, std::string_view field) {
  if (id > static_cast<uint32_t>(INT_MAX)) {
    return FieldError{std::string(field), "is out of range, got " + std::to_string(id)};
  }
  return vorex::RobotId(static_cast<int>(id));
}

std::optional<FieldError> CheckRobotName(const std::string& name, std::string_view field) {
  if (name.empty()) return Missing(std::string(field));
  if (name.size() > kMaxRobotNameBytes) {
    return FieldError{std::string(field), "must be at most " + std::to_string(kMaxRobotNameBytes) +
                                              " bytes, got " + std::to_string(name.size())};
  }
  const auto is_letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  if (!is_letter(name[0])) return FieldError{std::string(field), "must start with a letter"};
  for (char c : name) {
    if (!is_letter(c) && !(c >= '0' && c <= '9') && c != '_') {
      return FieldError{std::string(field), "may hold only letters, digits and '_'"};
    }
  }
  return std::nullopt;
}

std::optional<FieldError> CheckProtocolVersion(uint32_t version, std::string_view field) {
  if (version == 0) return Missing(std::string(field));
  if (version < kMinProtocolVersion || version > kProtocolVersion) {
    return FieldError{std::string(field), "version " + std::to_string(version) +
                                              " is not supported (this side speaks " +
                                              std::to_string(kMinProtocolVersion) + " to " +
                                              std::to_string(kProtocolVersion) + ")"};
  }
  return std::nullopt;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Parts.

Point2 ToWire(vorex::Point2 point) {
  Point2 wire;
  wire.set_x(point.x);
  wire.set_y(point.y);
  return wire;
}

Decoded<vorex::Point2> FromWire(const Point2& point, std::string_view field) {
  if (auto error = CheckFinite(point.x(), Join(field, "x"))) return *error;
  if (auto error = CheckFinite(point.y(), Join(field, "y"))) return *error;
  return vorex::Point2{point.x(), point.y()};
}

Pose2 ToWire(const vorex::Pose2& pose) {
  Pose2 wire;
  wire.set_x(pose.x);
  wire.set_y(pose.y);
  wire.set_yaw(pose.yaw);
  return wire;
}

Decoded<vorex::Pose2> FromWire(const Pose2& pose, std::string_view field) {
  if (auto error = CheckFinite(pose.x(), Join(field, "x"))) return *error;
  if (auto error = CheckFinite(pose.y(), Join(field, "y"))) return *error;
  if (auto error = CheckFinite(pose.yaw(), Join(field, "yaw"))) return *error;
  double yaw = pose.yaw();
  if (yaw < -std::numbers::pi || yaw >= std::numbers::pi) yaw = NormalizeAngle(yaw);
  return vorex::Pose2{pose.x(), pose.y(), yaw};
}

RobotSpec ToWire(const vorex::RobotSpec& spec) {
  RobotSpec wire;
  wire.set_radius(spec.radius);
  wire.set_max_linear_speed(spec.max_linear_speed);
  wire.set_max_linear_accel(spec.max_linear_accel);
  wire.set_max_angular_speed(spec.max_angular_speed);
  wire.set_max_angular_accel(spec.max_angular_accel);
  LidarSpec* lidar = wire.mutable_lidar();
  lidar->set_beams(static_cast<uint32_t>(spec.lidar.beams));
  lidar->set_angle_min(spec.lidar.angle_min);
  lidar->set_range_min(spec.lidar.range_min);
  lidar->set_range_max(spec.lidar.range_max);
  lidar->set_range_noise_stddev(spec.lidar.range_noise_stddev);
  return wire;
}

Decoded<vorex::RobotSpec> FromWire(const RobotSpec& spec, std::string_view field) {
  if (auto error = CheckPositive(spec.radius(), Join(field, "radius"))) return *error;
  if (auto error = CheckPositive(spec.max_linear_speed(), Join(field, "max_linear_speed"))) {
    return *error;
  }
  if (auto error = CheckPositive(spec.max_linear_accel(), Join(field, "max_linear_accel"))) {
    return *error;
  }
  if (auto error = CheckPositive(spec.max_angular_speed(), Join(field, "max_angular_speed"))) {
    return *error;
  }
  if (auto error = CheckPositive(spec.max_angular_accel(), Join(field, "max_angular_accel"))) {
    return *error;
  }
  const std::string lidar_field = Join(field, "lidar");
  if (!spec.has_lidar()) return Missing(lidar_field);
  const LidarSpec& lidar = spec.lidar();
  if (lidar.beams() < 1 || lidar.beams() > kMaxBeams) {
    return FieldError{Join(lidar_field, "beams"), "must be in [1, " + std::to_string(kMaxBeams) +
                                                      "], got " + std::to_string(lidar.beams())};
  }
  if (auto error = CheckFinite(lidar.angle_min(), Join(lidar_field, "angle_min"))) return *error;
  if (auto error = CheckNonNegative(lidar.range_min(), Join(lidar_field, "range_min"))) {
    return *error;
  }
  if (auto error = CheckAbove(lidar.range_max(), lidar.range_min(), true,
                              Join(lidar_field, "range_max"), "range_min")) {
    return *error;
  }
  if (auto error =
          CheckNonNegative(lidar.range_noise_stddev(), Join(lidar_field, "range_noise_stddev"))) {
    return *error;
  }
  vorex::RobotSpec out;
  out.radius = spec.radius();
  out.max_linear_speed = spec.max_linear_speed();
  out.max_linear_accel = spec.max_linear_accel();
  out.max_angular_speed = spec.max_angular_speed();
  out.max_angular_accel = spec.max_angular_accel();
  out.lidar.beams = static_cast<int>(lidar.beams());
  out.lidar.angle_min = lidar.angle_min();
  out.lidar.range_min = lidar.range_min();
  out.lidar.range_max = lidar.range_max();
  out.lidar.range_noise_stddev = lidar.range_noise_stddev();
  return out;
}

LaserScan ToWire(const vorex::LaserScan& scan) {
  LaserScan wire;
  wire.set_angle_min(scan.angle_min);
  wire.set_angle_increment(scan.angle_increment);
  wire.set_range_min(scan.range_min);
  wire.set_range_max(scan.range_max);
  wire.mutable_ranges()->Add(scan.ranges.begin(), scan.ranges.end());
  return wire;
}

Decoded<vorex::LaserScan> FromWire(const LaserScan& scan, int expected_beams,
                                   std::string_view field) {
  if (auto error = CheckFinite(scan.angle_min(), Join(field, "angle_min"))) return *error;
  if (auto error = CheckPositive(scan.angle_increment(), Join(field, "angle_increment"))) {
    return *error;
  }
  if (auto error = CheckNonNegative(scan.range_min(), Join(field, "range_min"))) return *error;
  if (auto error = CheckAbove(scan.range_max(), scan.range_min(), true, Join(field, "range_max"),
                              "range_min")) {
    return *error;
  }
  const std::string ranges_field = Join(field, "ranges");
  if (scan.ranges_size() != expected_beams) {
    return FieldError{ranges_field, "has " + std::to_string(scan.ranges_size()) +
                                        " ranges, the robot declared " +
                                        std::to_string(expected_beams) + " beams"};
  }
  vorex::LaserScan out;
  out.angle_min = scan.angle_min();
  out.angle_increment = scan.angle_increment();
  out.range_min = scan.range_min();
  out.range_max = scan.range_max();
  out.ranges.reserve(static_cast<size_t>(scan.ranges_size()));
  for (int i = 0; i < scan.ranges_size(); ++i) {
    const float range = scan.ranges(i);
    // REP-117's readings pass as they are: +Inf (no return within range_max), -Inf (an object
    // closer than range_min) and NaN (no valid reading). Only a finite negative range is wrong.
    if (std::isfinite(range) && range < 0.0f) {
      const std::string beam_field = Indexed(ranges_field, static_cast<size_t>(i));
      if (auto error = CheckNonNegative(range, beam_field)) return *error;
    }
    out.ranges.push_back(range);
  }
  return out;
}

MapGeometry ToWire(const GridGeometry& geometry) {
  MapGeometry wire;
  wire.set_resolution(geometry.resolution());
  *wire.mutable_origin() = ToWire(geometry.origin());
  wire.set_width(static_cast<uint32_t>(geometry.width()));
  wire.set_height(static_cast<uint32_t>(geometry.height()));
  return wire;
}

Decoded<GridGeometry> FromWire(const MapGeometry& geometry, std::string_view field) {
  if (auto error = CheckPositive(geometry.resolution(), Join(field, "resolution"))) {
    return *error;
  }
  const std::string origin_field = Join(field, "origin");
  if (!geometry.has_origin()) return Missing(origin_field);
  Decoded<vorex::Point2> origin = FromWire(geometry.origin(), origin_field);
  if (!origin.ok()) return origin.error();
  if (geometry.width() == 0) return FieldError{Join(field, "width"), "must be at least 1"};
  if (geometry.height() == 0) return FieldError{Join(field, "height"), "must be at least 1"};
  // Two uint32 sides: their product fits uint64 (not int64: sides near 2^32 overflowed it).
  const uint64_t cells = uint64_t{geometry.width()} * uint64_t{geometry.height()};
  if (cells > static_cast<uint64_t>(kMaxMapCells)) {
    return FieldError{std::string(field), "width * height must be at most " +
                                              std::to_string(kMaxMapCells) + " cells, got " +
                                              std::to_string(cells)};
  }
  return GridGeometry(
      geometry.resolution(), origin.value(),
      GridSize{static_cast<int>(geometry.width()), static_cast<int>(geometry.height())});
}

GoalOutcome::Status ToWire(GoalStatus status) {
  switch (status) {
    case GoalStatus::kReached:
      return GoalOutcome::REACHED;
    case GoalStatus::kUnreachable:
      return GoalOutcome::UNREACHABLE;
    case GoalStatus::kBlocked:
      return GoalOutcome::BLOCKED;
    case GoalStatus::kTimedOut:
      return GoalOutcome::TIMED_OUT;
    case GoalStatus::kActive:
      break;
  }
  return GoalOutcome::STATUS_UNSPECIFIED;
}

Decoded<GoalStatus> FromWire(GoalOutcome::Status status, std::string_view field) {
  switch (status) {
    case GoalOutcome::REACHED:
      return GoalStatus::kReached;
    case GoalOutcome::UNREACHABLE:
      return GoalStatus::kUnreachable;
    case GoalOutcome::BLOCKED:
      return GoalStatus::kBlocked;
    case GoalOutcome::TIMED_OUT:
      return GoalStatus::kTimedOut;
    case GoalOutcome::STATUS_UNSPECIFIED:
      return Missing(std::string(field));
    default:
      break;
  }
  return FieldError{std::string(field),
                    "unknown value " + std::to_string(static_cast<int>(status))};
}

// ---------------------------------------------------------------------------------------
// Messages.

Hello ToWire(const HelloInfo& hello) {
  Hello wire;
  wire.set_protocol_version(hello.protocol_version);
  wire.set_fleet_token(hello.fleet_token);
  wire.set_robot_name(hello.robot_name);
  *wire.mutable_spec() = ToWire(hello.spec);
  if (hello.start_pose) *wire.mutable_start_pose() = ToWire(*hello.start_pose);
  wire.set_fleet_size(hello.fleet_size);
  if (hello.map_hint) *wire.mutable_map_hint() = ToWire(*hello.map_hint);
  wire.set_episode_seed(hello.episode_seed);
  return wire;
}

Decoded<HelloInfo> FromWire(const Hello& hello) {
  if (auto error = CheckProtocolVersion(hello.protocol_version(), "hello.protocol_version")) {
    return *error;
  }
  if (auto error = CheckRobotName(hello.robot_name(), "hello.robot_name")) return *error;
  if (!hello.has_spec()) return Missing("hello.spec");
  Decoded<vorex::RobotSpec> spec = FromWire(hello.spec(), "hello.spec");
  if (!spec.ok()) return spec.error();
  std::optional<vorex::Pose2> start;
  if (hello.has_start_pose()) {
    Decoded<vorex::Pose2> pose = FromWire(hello.start_pose(), "hello.start_pose");
    if (!pose.ok()) return pose.error();
    start = pose.value();
  } else if (hello.protocol_version() < 2) {
    return FieldError{"hello.start_pose",
                      "is missing (a robot without a start pose needs protocol version 2)"};
  }
  std::optional<GridGeometry> map_hint;
  if (hello.has_map_hint()) {
    Decoded<GridGeometry> map = FromWire(hello.map_hint(), "hello.map_hint");
    if (!map.ok()) return map.error();
    map_hint = map.value();
  }
  return HelloInfo{hello.protocol_version(),
                   hello.fleet_token(),
                   hello.robot_name(),
                   std::move(spec).value(),
                   start,
                   hello.fleet_size(),
                   map_hint,
                   hello.episode_seed()};
}

Welcome ToWire(const WelcomeInfo& welcome) {
  Welcome wire;
  wire.set_robot_id(static_cast<uint32_t>(welcome.robot.value));
  wire.set_run_id(welcome.run_id);
  wire.set_episode_id(welcome.episode_id);
  wire.set_protocol_version(welcome.protocol_version);
  *wire.mutable_map() = ToWire(welcome.map);
  wire.set_max_frame_bytes(welcome.max_frame_bytes);
  wire.set_silence_timeout_s(welcome.silence_timeout_s);
  wire.set_strategy(welcome.strategy);
  return wire;
}

Decoded<WelcomeInfo> FromWire(const Welcome& welcome) {
  Decoded<vorex::RobotId> robot = RobotIdFromWire(welcome.robot_id(), "welcome.robot_id");
  if (!robot.ok()) return robot.error();
  if (auto error = CheckProtocolVersion(welcome.protocol_version(), "welcome.protocol_version")) {
    return *error;
  }
  if (!welcome.has_map()) return Missing("welcome.map");
  Decoded<GridGeometry> map = FromWire(welcome.map(), "welcome.map");
  if (!map.ok()) return map.error();
  if (auto error = CheckNonNegative(welcome.silence_timeout_s(), "welcome.silence_timeout_s")) {
    return *error;
  }
  return WelcomeInfo{robot.value(),
                     welcome.run_id(),
                     welcome.episode_id(),
                     welcome.protocol_version(),
                     map.value(),
                     welcome.max_frame_bytes(),
                     welcome.silence_timeout_s(),
                     welcome.strategy()};
}

Observation ToWire(const ObservationInfo& observation) {
  Observation wire;
  wire.set_robot_id(static_cast<uint32_t>(observation.robot.value));
  wire.set_stamp_s(observation.stamp_s);
  *wire.mutable_pose() = ToWire(observation.pose);
  *wire.mutable_scan() = ToWire(observation.scan);
  return wire;
}

Decoded<ObservationInfo> FromWire(const Observation& observation, int expected_beams) {
  Decoded<vorex::RobotId> robot = RobotIdFromWire(observation.robot_id(), "observation.robot_id");
  if (!robot.ok()) return robot.error();
  if (auto error = CheckFinite(observation.stamp_s(), "observation.stamp_s")) return *error;
  if (!observation.has_pose()) return Missing("observation.pose");
  Decoded<vorex::Pose2> pose = FromWire(observation.pose(), "observation.pose");
  if (!pose.ok()) return pose.error();
  if (!observation.has_scan()) return Missing("observation.scan");
  Decoded<vorex::LaserScan> scan = FromWire(observation.scan(), expected_beams, "observation.scan");
  if (!scan.ok()) return scan.error();
  return ObservationInfo{robot.value(), observation.stamp_s(), pose.value(),
                         std::move(scan).value()};
}

GoalRequest ToWire(const GoalRequestInfo& request) {
  GoalRequest wire;
  wire.set_robot_id(static_cast<uint32_t>(request.robot.value));
  wire.set_stamp_s(request.stamp_s);
  return wire;
}

Decoded<GoalRequestInfo> FromWire(const GoalRequest& request) {
  Decoded<vorex::RobotId> robot = RobotIdFromWire(request.robot_id(), "goal_request.robot_id");
  if (!robot.ok()) return robot.error();
  if (auto error = CheckFinite(request.stamp_s(), "goal_request.stamp_s")) return *error;
  return GoalRequestInfo{robot.value(), request.stamp_s()};
}

Goal::NoTargetReason ToWire(vorex::NoTargetReason reason) {
  switch (reason) {
    case vorex::NoTargetReason::kNone:
      return Goal::NO_TARGET_REASON_UNSPECIFIED;
    case vorex::NoTargetReason::kDone:
      return Goal::DONE;
    case vorex::NoTargetReason::kNoFrontier:
      return Goal::NO_FRONTIER;
    case vorex::NoTargetReason::kOutOfTime:
      return Goal::OUT_OF_TIME;
    case vorex::NoTargetReason::kPaused:
      return Goal::PAUSED;
    case vorex::NoTargetReason::kStopped:
      return Goal::STOPPED;
    case vorex::NoTargetReason::kOutOfService:
      return Goal::OUT_OF_SERVICE;
    case vorex::NoTargetReason::kReturnedHome:
      return Goal::RETURNED_HOME;
  }
  return Goal::NO_TARGET_REASON_UNSPECIFIED;
}

std::optional<vorex::NoTargetReason> FromWire(Goal::NoTargetReason reason) {
  switch (reason) {
    case Goal::DONE:
      return vorex::NoTargetReason::kDone;
    case Goal::NO_FRONTIER:
      return vorex::NoTargetReason::kNoFrontier;
    case Goal::OUT_OF_TIME:
      return vorex::NoTargetReason::kOutOfTime;
    case Goal::PAUSED:
      return vorex::NoTargetReason::kPaused;
    case Goal::STOPPED:
      return vorex::NoTargetReason::kStopped;
    case Goal::OUT_OF_SERVICE:
      return vorex::NoTargetReason::kOutOfService;
    case Goal::RETURNED_HOME:
      return vorex::NoTargetReason::kReturnedHome;
    default:
      return std::nullopt;
  }
}

Goal ToWire(const GoalInfo& goal) {
  Goal wire;
  wire.set_robot_id(static_cast<uint32_t>(goal.robot.value));
  wire.set_step(static_cast<uint32_t>(goal.step));
  if (goal.target) *wire.mutable_target() = ToWire(*goal.target);
  for (const vorex::Point2& vertex : goal.cell) *wire.add_cell() = ToWire(vertex);
  if (!goal.target) wire.set_no_target_reason(ToWire(goal.no_target));
  switch (goal.cell_kind) {
    case vorex::CellKind::kNone:
      break;
    case vorex::CellKind::kGeodesic:
      wire.set_cell_kind(Goal::GEODESIC);
      break;
    case vorex::CellKind::kEuclidean:
      wire.set_cell_kind(Goal::EUCLIDEAN);
      break;
  }
  if (goal.frame == vorex::GoalFrame::kOdom) wire.set_frame(Goal::ODOM);
  if (goal.odom_target) *wire.mutable_odom_target() = ToWire(*goal.odom_target);
  return wire;
}

Decoded<GoalInfo> FromWire(const Goal& goal) {
  Decoded<vorex::RobotId> robot = RobotIdFromWire(goal.robot_id(), "goal.robot_id");
  if (!robot.ok()) return robot.error();
  if (goal.step() > static_cast<uint32_t>(INT_MAX)) {
    return FieldError{"goal.step", "is out of range, got " + std::to_string(goal.step())};
  }
  GoalInfo out;
  out.robot = robot.value();
  out.step = static_cast<int>(goal.step());
  if (goal.has_target()) {
    Decoded<vorex::Pose2> target = FromWire(goal.target(), "goal.target");
    if (!target.ok()) return target.error();
    out.target = target.value();
  }
  if (goal.cell_size() > 0 && goal.cell_size() < 3) {
    return FieldError{"goal.cell", "a polygon needs at least 3 vertices, got " +
                                       std::to_string(goal.cell_size())};
  }
  out.cell.reserve(static_cast<size_t>(goal.cell_size()));
  for (int i = 0; i < goal.cell_size(); ++i) {
    Decoded<vorex::Point2> vertex =
        FromWire(goal.cell(i), Indexed("goal.cell", static_cast<size_t>(i)));
    if (!vertex.ok()) return vertex.error();
    out.cell.push_back(vertex.value());
  }
  // Unknown enum values (a later protocol's reason or kind) read as the nearest meaning this
  // build knows: a reason it cannot name is "no frontier", a kind it cannot name is "none".
  if (!goal.has_target()) {
    out.no_target = vorex::NoTargetReason::kNoFrontier;
    if (const std::optional<vorex::NoTargetReason> reason = FromWire(goal.no_target_reason())) {
      out.no_target = *reason;
    }
  }
  if (goal.cell_kind() == Goal::GEODESIC) out.cell_kind = vorex::CellKind::kGeodesic;
  if (goal.cell_kind() == Goal::EUCLIDEAN) out.cell_kind = vorex::CellKind::kEuclidean;
  if (goal.frame() != Goal::MAP && goal.frame() != Goal::ODOM) {
    return FieldError{"goal.frame", "is not MAP or ODOM, got " + std::to_string(goal.frame())};
  }
  if (goal.frame() == Goal::ODOM) out.frame = vorex::GoalFrame::kOdom;
  if (goal.has_odom_target()) {
    Decoded<vorex::Pose2> target = FromWire(goal.odom_target(), "goal.odom_target");
    if (!target.ok()) return target.error();
    out.odom_target = target.value();
  }
  return out;
}

MapAlignment ToWire(const MapAlignmentInfo& alignment) {
  MapAlignment wire;
  wire.set_robot_id(static_cast<uint32_t>(alignment.robot.value));
  wire.set_aligned(alignment.alignment.aligned);
  *wire.mutable_map_from_odom() = ToWire(alignment.alignment.map_from_odom);
  wire.set_score(alignment.alignment.score);
  wire.set_agreement(alignment.alignment.agreement);
  wire.set_revision(static_cast<uint32_t>(alignment.alignment.revision));
  wire.set_stamp_s(alignment.alignment.stamp_s);
  wire.set_reason(alignment.reason);
  return wire;
}

Decoded<MapAlignmentInfo> FromWire(const MapAlignment& alignment) {
  Decoded<vorex::RobotId> robot = RobotIdFromWire(alignment.robot_id(), "alignment.robot_id");
  if (!robot.ok()) return robot.error();
  MapAlignmentInfo out;
  out.robot = robot.value();
  out.alignment.aligned = alignment.aligned();
  if (alignment.aligned() && !alignment.has_map_from_odom()) {
    return Missing("alignment.map_from_odom");
  }
  if (alignment.has_map_from_odom()) {
    Decoded<vorex::Pose2> t = FromWire(alignment.map_from_odom(), "alignment.map_from_odom");
    if (!t.ok()) return t.error();
    out.alignment.map_from_odom = t.value();
  }
  const auto unit = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  if (!unit(alignment.score())) {
    return FieldError{"alignment.score",
                      "must lie in [0, 1], got " + std::to_string(alignment.score())};
  }
  if (!unit(alignment.agreement())) {
    return FieldError{"alignment.agreement",
                      "must lie in [0, 1], got " + std::to_string(alignment.agreement())};
  }
  if (!std::isfinite(alignment.stamp_s())) {
    return FieldError{"alignment.stamp_s", "is not finite"};
  }
  if (alignment.revision() > static_cast<uint32_t>(INT_MAX)) {
    return FieldError{"alignment.revision", "is out of range"};
  }
  out.alignment.score = alignment.score();
  out.alignment.agreement = alignment.agreement();
  out.alignment.revision = static_cast<int>(alignment.revision());
  out.alignment.stamp_s = alignment.stamp_s();
  out.reason = alignment.reason();
  return out;
}

GoalOutcome ToWire(const OutcomeInfo& outcome) {
  assert(outcome.status != GoalStatus::kActive);
  GoalOutcome wire;
  wire.set_robot_id(static_cast<uint32_t>(outcome.robot.value));
  wire.set_status(ToWire(outcome.status));
  wire.set_stamp_s(outcome.stamp_s);
  return wire;
}

Decoded<OutcomeInfo> FromWire(const GoalOutcome& outcome) {
  Decoded<vorex::RobotId> robot = RobotIdFromWire(outcome.robot_id(), "goal_outcome.robot_id");
  if (!robot.ok()) return robot.error();
  Decoded<GoalStatus> status = FromWire(outcome.status(), "goal_outcome.status");
  if (!status.ok()) return status.error();
  if (auto error = CheckFinite(outcome.stamp_s(), "goal_outcome.stamp_s")) return *error;
  return OutcomeInfo{robot.value(), status.value(), outcome.stamp_s()};
}

}  // namespace vorex::wire
