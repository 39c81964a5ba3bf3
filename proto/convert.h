#pragma once
// Conversions between the wire messages (proto/vorex.proto, namespace vorex::wire) and the
// in-process types of core/. ToWire trusts its input (it comes from our own code); FromWire
// checks every field a peer sent and returns either the value or a FieldError naming the
// first bad field by its path in the envelope, e.g. "observation.scan.ranges[17]: is NaN".
// Nothing here throws for bad input.
//
// The *Info structs are the validated contents of one message. They carry more than the
// decision service's own types (client/decision_service.h, a layer below this one): HelloInfo
// is RobotHello plus the protocol version and the fleet token, GoalInfo is GoalReply plus the
// target's yaw and the robot's Voronoi cell. Robot ids are vorex::RobotId (a uint32 on the wire, at
// most INT_MAX).

#include <cassert>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "core/decision_record.h"
#include "core/goal_status.h"
#include "core/grid_geometry.h"
#include "core/laser_scan.h"
#include "core/odom_alignment.h"
#include "core/pose.h"
#include "core/robot_id.h"
#include "core/robot_spec.h"
#include "proto/vorex.pb.h"

namespace vorex::wire {

// The protocol version this code speaks (Hello.protocol_version, Welcome.protocol_version),
// and the oldest it still accepts from a robot: version 2 added the operator's messages and odom
// robots (a Hello without start_pose, answered with MapAlignment and Goal.frame); a version-1
// robot must state its start pose and is served as before. A robot's Hello may say 1 or 2 and
// its Welcome says the same. An OperatorHello must say 2.
inline constexpr uint32_t kProtocolVersion = 2;
inline constexpr uint32_t kMinProtocolVersion = 1;

// Limits a decoded message must respect beyond its types' own invariants.
inline constexpr uint32_t kMaxBeams = 65536;               // LidarSpec.beams
inline constexpr size_t kMaxRobotNameBytes = 64;           // Hello.robot_name
inline constexpr int64_t kMaxMapCells = int64_t{1} << 28;  // MapGeometry width * height

// What was wrong with a received message.
struct FieldError {
  std::string field;   // the offending field's path, e.g. "hello.spec.lidar.beams"
  std::string reason;  // what is wrong with it, e.g. "must be at least 1, got 0"

  // "field: reason", the text for Error.message.
  std::string ToString() const { return field + ": " + reason; }
};

// A decoded value, or the reason there is none.
template <class T>
class Decoded {
 public:
  Decoded(T value) : value_or_error_(std::move(value)) {}           // NOLINT: implicit by design
  Decoded(FieldError error) : value_or_error_(std::move(error)) {}  // NOLINT

  bool ok() const { return value_or_error_.index() == 0; }
  const T& value() const& {
    assert(ok());
    return std::get<0>(value_or_error_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(value_or_error_));
  }
  const FieldError& error() const {
    assert(!ok());
    return std::get<1>(value_or_error_);
  }
  // The value, or std::invalid_argument with the error's text: for data of our own that must
  // be valid (a checkpoint read back), not for what a peer sent.
  T ValueOrThrow() && {
    if (!ok()) throw std::invalid_argument(error().ToString());
    return std::get<0>(std::move(value_or_error_));
  }

 private:
  std::variant<T, FieldError> value_or_error_;
};

// ---------------------------------------------------------------------------------------
// Messages. The "field" of an error starts with the message's name in its envelope.

struct HelloInfo {
  uint32_t protocol_version = kProtocolVersion;
  std::string fleet_token;
  std::string robot_name;  // 1 to kMaxRobotNameBytes of [A-Za-z0-9_], starting with a letter
  vorex::RobotSpec spec;
  // "map" frame; nullopt (version 2 only): an odom robot (client/decision_service.h RobotHello)
  std::optional<vorex::Pose2> start_pose{};
  uint32_t fleet_size = 0;  // 0: not stated
  std::optional<GridGeometry> map_hint;
  uint64_t episode_seed = 0;  // 0: not stated
};

struct WelcomeInfo {
  vorex::RobotId robot;
  uint64_t run_id = 0;
  uint64_t episode_id = 0;
  uint32_t protocol_version = kProtocolVersion;
  GridGeometry map;
  uint32_t max_frame_bytes = 0;  // [bytes]; 0: not stated
  double silence_timeout_s = 0;  // [s]; 0: not stated
  std::string strategy;          // empty: not stated
};

struct ObservationInfo {
  vorex::RobotId robot;
  double stamp_s = 0.0;  // [s]
  vorex::Pose2 pose;     // "map" frame; an odom robot's own odom frame
  vorex::LaserScan scan;
};

struct GoalRequestInfo {
  vorex::RobotId robot;
  double stamp_s = 0.0;  // [s]
};

struct GoalInfo {
  vorex::RobotId robot;
  int step = 0;
  std::optional<vorex::Pose2> target;  // "map" frame; nullopt: nothing left for the robot
  std::vector<vorex::Point2> cell;     // [m], "map" frame, counter-clockwise; may be empty
  // Why there is no target: kNone with a target (and from a server that sends no reason; a
  // targetless Goal without reason reads as kNoFrontier, the one reason such servers had).
  vorex::NoTargetReason no_target = vorex::NoTargetReason::kNone;
  vorex::CellKind cell_kind = vorex::CellKind::kNone;
  // The frame of "target" and "cell" (version 2; kMap from older servers), and an odom robot's
  // target in its own odom frame.
  vorex::GoalFrame frame = vorex::GoalFrame::kMap;
  std::optional<vorex::Pose2> odom_target{};
};

struct MapAlignmentInfo {
  vorex::RobotId robot;
  vorex::OdomAlignment alignment;
  std::string reason;  // for people; may be empty
};

struct OutcomeInfo {
  vorex::RobotId robot;
  GoalStatus status = GoalStatus::kReached;  // never kActive
  double stamp_s = 0.0;                      // [s]
};

Hello ToWire(const HelloInfo& hello);
// Rejects a protocol_version outside [kMinProtocolVersion, kProtocolVersion], a bad robot name, a
// bad spec, a non-finite start pose and, in version 1, a missing one.
Decoded<HelloInfo> FromWire(const Hello& hello);

Welcome ToWire(const WelcomeInfo& welcome);
Decoded<WelcomeInfo> FromWire(const Welcome& welcome);

Observation ToWire(const ObservationInfo& observation);
// "expected_beams": the beam count the robot declared in its Hello (spec.lidar.beams); a scan
// with any other number of ranges is rejected.
Decoded<ObservationInfo> FromWire(const Observation& observation, int expected_beams);

GoalRequest ToWire(const GoalRequestInfo& request);
Decoded<GoalRequestInfo> FromWire(const GoalRequest& request);

// A no-target reason on the wire (kNone: NO_TARGET_REASON_UNSPECIFIED), and back (nullopt for
// UNSPECIFIED and for values this build does not know).
Goal::NoTargetReason ToWire(vorex::NoTargetReason reason);
std::optional<vorex::NoTargetReason> FromWire(Goal::NoTargetReason reason);
Goal ToWire(const GoalInfo& goal);
Decoded<GoalInfo> FromWire(const Goal& goal);

MapAlignment ToWire(const MapAlignmentInfo& alignment);
// Rejects a missing transform when aligned, a non-finite one, score or agreement outside
// [0, 1], a non-finite stamp.
Decoded<MapAlignmentInfo> FromWire(const MapAlignment& alignment);

// "outcome.status" must not be kActive (asserted): only an ended goal has an outcome.
GoalOutcome ToWire(const OutcomeInfo& outcome);
Decoded<OutcomeInfo> FromWire(const GoalOutcome& outcome);

// ---------------------------------------------------------------------------------------
// Parts. "field" is the path of the part in its message, used to name a bad field.

Point2 ToWire(vorex::Point2 point);
Decoded<vorex::Point2> FromWire(const Point2& point, std::string_view field);

// A finite yaw outside [-pi, pi) is wrapped into it; one inside is kept exactly.
Pose2 ToWire(const vorex::Pose2& pose);
Decoded<vorex::Pose2> FromWire(const Pose2& pose, std::string_view field);

// LidarSpec's angle increment is not on the wire: it is 2 pi / beams. Its noise is.
RobotSpec ToWire(const vorex::RobotSpec& spec);
Decoded<vorex::RobotSpec> FromWire(const RobotSpec& spec, std::string_view field);

LaserScan ToWire(const vorex::LaserScan& scan);
// Every range must be >= 0 or one of REP-117's special values, which are kept as they are:
// +Inf (no return within range_max: the beam saw free space up to range_max), -Inf (an object
// closer than range_min: nothing is known) and NaN (an invalid reading: the beam is ignored).
// A finite negative range is refused.
Decoded<vorex::LaserScan> FromWire(const LaserScan& scan, int expected_beams,
                                   std::string_view field);

MapGeometry ToWire(const GridGeometry& geometry);
Decoded<GridGeometry> FromWire(const MapGeometry& geometry, std::string_view field);

// kActive has no wire value and maps to STATUS_UNSPECIFIED, which FromWire rejects.
GoalOutcome::Status ToWire(GoalStatus status);
// Accepts REACHED, UNREACHABLE, BLOCKED, TIMED_OUT; rejects STATUS_UNSPECIFIED ("missing")
// and any value this version does not know.
Decoded<GoalStatus> FromWire(GoalOutcome::Status status, std::string_view field);

}  // namespace vorex::wire
