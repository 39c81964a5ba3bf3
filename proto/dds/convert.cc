#include "proto/dds/convert.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace vorex::dds {
namespace {

char* Dup(std::string_view s) {
  char* out = static_cast<char*>(dds_alloc(s.size() + 1));
  std::memcpy(out, s.data(), s.size());
  out[s.size()] = '\0';
  return out;
}

std::string Str(const char* s) { return s == nullptr ? std::string() : std::string(s); }

// Fills a Cyclone sequence (any dds_sequence_* struct) with "n" elements copied from "data".
template <class Seq, class T>
void SetSequence(Seq& seq, const T* data, size_t n) {
  seq._maximum = static_cast<uint32_t>(n);
  seq._length = static_cast<uint32_t>(n);
  seq._release = true;
  if (n == 0) {
    seq._buffer = nullptr;
    return;
  }
  seq._buffer = static_cast<decltype(seq._buffer)>(dds_alloc(n * sizeof(T)));
  std::memcpy(seq._buffer, data, n * sizeof(T));
}

double WrapAngle(double a) {
  if (a >= -std::numbers::pi && a < std::numbers::pi) return a;
  const double w = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return w >= std::numbers::pi ? w - 2.0 * std::numbers::pi : w;
}

double PlanarYaw(double z, double w) { return WrapAngle(2.0 * std::atan2(z, w)); }

// Keeps the declared double when the float32 on the wire is that double rounded.
double Restore(float value, std::optional<double> declared) {
  if (declared && static_cast<float>(*declared) == value) return *declared;
  return value;
}

void SetPose2(geometry_msgs_msg_dds__Pose2D_& out, const wire::Pose2& pose) {
  out.x = pose.x();
  out.y = pose.y();
  out.theta = pose.yaw();
}

void SetPose2(wire::Pose2* out, const geometry_msgs_msg_dds__Pose2D_& pose) {
  out->set_x(pose.x);
  out->set_y(pose.y);
  out->set_yaw(pose.theta);
}

void SetGeometry(vorex_msgs_msg_dds__MapGeometry_& out, bool is_set, const wire::MapGeometry& g) {
  out.is_set = is_set;
  out.resolution = g.resolution();
  out.origin.x = g.origin().x();
  out.origin.y = g.origin().y();
  out.width = g.width();
  out.height = g.height();
}

void SetGeometry(wire::MapGeometry* out, const vorex_msgs_msg_dds__MapGeometry_& g) {
  out->set_resolution(g.resolution);
  out->mutable_origin()->set_x(g.origin.x);
  out->mutable_origin()->set_y(g.origin.y);
  out->set_width(g.width);
  out->set_height(g.height);
}

template <class Msg>
void SetAddress(Msg& msg, const Address& to) {
  msg.robot_name = Dup(to.robot);
  std::memcpy(msg.participant_guid, to.participant.data(), to.participant.size());
  msg.seq = to.seq;
}

// The fields Hello_ and OdomHello_ share (all of OdomHello_'s).
template <class Msg>
void SetHello(Msg& m, const wire::Hello& hello, uint32_t seq, bool await_discovery) {
  m.robot_name = Dup(hello.robot_name());
  m.seq = seq;
  m.protocol_version = hello.protocol_version();
  m.fleet_token = Dup(hello.fleet_token());
  const wire::RobotSpec& spec = hello.spec();
  m.spec.radius = spec.radius();
  m.spec.max_linear_speed = spec.max_linear_speed();
  m.spec.max_linear_accel = spec.max_linear_accel();
  m.spec.max_angular_speed = spec.max_angular_speed();
  m.spec.max_angular_accel = spec.max_angular_accel();
  m.spec.lidar.beams = spec.lidar().beams();
  m.spec.lidar.angle_min = spec.lidar().angle_min();
  m.spec.lidar.range_min = spec.lidar().range_min();
  m.spec.lidar.range_max = spec.lidar().range_max();
  m.spec.lidar.range_noise_stddev = spec.lidar().range_noise_stddev();
  m.fleet_size = hello.fleet_size();
  SetGeometry(m.map_hint, hello.has_map_hint(), hello.map_hint());
  m.episode_seed = hello.episode_seed();
  m.await_discovery = await_discovery;
}

template <class Msg>
void SetHello(wire::Hello* hello, const Msg& m) {
  hello->set_protocol_version(m.protocol_version);
  hello->set_fleet_token(Str(m.fleet_token));
  hello->set_robot_name(Str(m.robot_name));
  wire::RobotSpec* spec = hello->mutable_spec();
  spec->set_radius(m.spec.radius);
  spec->set_max_linear_speed(m.spec.max_linear_speed);
  spec->set_max_linear_accel(m.spec.max_linear_accel);
  spec->set_max_angular_speed(m.spec.max_angular_speed);
  spec->set_max_angular_accel(m.spec.max_angular_accel);
  wire::LidarSpec* lidar = spec->mutable_lidar();
  lidar->set_beams(m.spec.lidar.beams);
  lidar->set_angle_min(m.spec.lidar.angle_min);
  lidar->set_range_min(m.spec.lidar.range_min);
  lidar->set_range_max(m.spec.lidar.range_max);
  lidar->set_range_noise_stddev(m.spec.lidar.range_noise_stddev);
  hello->set_fleet_size(m.fleet_size);
  if (m.map_hint.is_set) SetGeometry(hello->mutable_map_hint(), m.map_hint);
  hello->set_episode_seed(m.episode_seed);
}

// The fields Goal_ and OdomGoal_ share: the address, the step, the target and the cell.
template <class Msg>
void SetGoal(Msg& m, const wire::Goal& goal, const Address& to) {
  SetAddress(m, to);
  m.robot_id = goal.robot_id();
  m.step = goal.step();
  m.has_target = goal.has_target();
  SetPose2(m.target, goal.target());
  std::vector<vorex_msgs_msg_dds__Point2_> cell;
  cell.reserve(static_cast<size_t>(goal.cell_size()));
  for (const wire::Point2& p : goal.cell()) cell.push_back({p.x(), p.y()});
  SetSequence(m.cell, cell.data(), cell.size());
}

template <class Msg>
void SetGoal(wire::Goal* goal, const Msg& m) {
  goal->set_robot_id(m.robot_id);
  goal->set_step(m.step);
  if (m.has_target) SetPose2(goal->mutable_target(), m.target);
  for (uint32_t i = 0; i < m.cell._length; ++i) {
    wire::Point2* p = goal->add_cell();
    p->set_x(m.cell._buffer[i].x);
    p->set_y(m.cell._buffer[i].y);
  }
}

}  // namespace

std::string ScanTopic(std::string_view robot) { return "rt/" + std::string(robot) + "/scan"; }
std::string PoseTopic(std::string_view robot) { return "rt/" + std::string(robot) + "/pose"; }
std::string GoalPoseTopic(std::string_view robot) {
  return "rt/" + std::string(robot) + "/goal_pose";
}
std::string OdomFrame(std::string_view robot) { return std::string(robot) + "/odom"; }

TimeMsg ToTime(double stamp_s) {
  constexpr TimeMsg kInvalid{0, 0xffffffffu};
  if (!std::isfinite(stamp_s)) return kInvalid;
  double sec = std::floor(stamp_s);
  if (sec < std::numeric_limits<int32_t>::min() || sec > std::numeric_limits<int32_t>::max()) {
    return kInvalid;
  }
  double ns = std::round((stamp_s - sec) * 1e9);
  if (ns >= 1e9) {
    ns = 0;
    sec += 1;
    if (sec > std::numeric_limits<int32_t>::max()) return kInvalid;
  }
  return TimeMsg{static_cast<int32_t>(sec), static_cast<uint32_t>(ns)};
}

double FromTime(const TimeMsg& time) {
  if (time.nanosec >= 1000000000u) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(time.sec) + static_cast<double>(time.nanosec) / 1e9;
}

bool SameTime(const TimeMsg& a, const TimeMsg& b) {
  return a.sec == b.sec && a.nanosec == b.nanosec;
}

QuaternionMsg YawToQuaternion(double yaw) {
  double z = std::sin(yaw / 2.0);
  double w = std::cos(yaw / 2.0);
  if (w < 0.0) {
    z = -z;
    w = -w;
  }
  const double target = WrapAngle(yaw);
  if (std::isfinite(yaw) && PlanarYaw(z, w) != target) {
    // The rounding of sin, cos and atan2 moved the yaw by an ulp or two: look for the nearby
    // quaternion that decodes to the yaw exactly.
    constexpr int kZSteps = 32;
    constexpr int kWSteps = 4;
    for (int dw = 0; dw <= kWSteps; ++dw) {
      for (int sw : {1, -1}) {
        if (dw == 0 && sw < 0) continue;
        double w2 = w;
        for (int i = 0; i < dw; ++i) w2 = std::nextafter(w2, sw > 0 ? 2.0 : -2.0);
        for (int sz : {1, -1}) {
          double z2 = z;
          for (int i = 0; i < kZSteps; ++i) {
            z2 = std::nextafter(z2, sz > 0 ? 2.0 : -2.0);
            if (PlanarYaw(z2, w2) == target) return QuaternionMsg{0.0, 0.0, z2, w2};
          }
        }
      }
    }
  }
  return QuaternionMsg{0.0, 0.0, z, w};
}

double QuaternionToYaw(const QuaternionMsg& q) {
  if (q.x == 0.0 && q.y == 0.0) return PlanarYaw(q.z, q.w);
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

// ---------------------------------------------------------------------------------------
// Robot -> server.

Sample<HelloMsg> ToDds(const wire::Hello& hello, uint32_t seq, bool await_discovery) {
  Sample<HelloMsg> s(vorex_msgs_msg_dds__Hello__desc);
  SetHello(s.msg, hello, seq, await_discovery);
  SetPose2(s.msg.start_pose, hello.start_pose());
  return s;
}

Sample<GoalRequestMsg> ToDds(const wire::GoalRequest& request, std::string_view robot,
                             Order order) {
  Sample<GoalRequestMsg> s(vorex_msgs_msg_dds__GoalRequest__desc);
  s.msg.robot_name = Dup(robot);
  s.msg.seq = order.seq;
  s.msg.observations_before = order.observations_before;
  s.msg.robot_id = request.robot_id();
  s.msg.stamp_s = request.stamp_s();
  return s;
}

Sample<GoalOutcomeMsg> ToDds(const wire::GoalOutcome& outcome, std::string_view robot,
                             Order order) {
  Sample<GoalOutcomeMsg> s(vorex_msgs_msg_dds__GoalOutcome__desc);
  s.msg.robot_name = Dup(robot);
  s.msg.seq = order.seq;
  s.msg.observations_before = order.observations_before;
  s.msg.robot_id = outcome.robot_id();
  s.msg.status = static_cast<uint32_t>(outcome.status());
  s.msg.stamp_s = outcome.stamp_s();
  return s;
}

Sample<EpisodeReportMsg> ToDds(const wire::EpisodeReport& report, std::string_view robot,
                               Order order) {
  Sample<EpisodeReportMsg> s(vorex_msgs_msg_dds__EpisodeReport__desc);
  s.msg.robot_name = Dup(robot);
  s.msg.seq = order.seq;
  s.msg.observations_before = order.observations_before;
  s.msg.robot_id = report.robot_id();
  s.msg.end = static_cast<uint32_t>(report.end());
  s.msg.steps = report.steps();
  s.msg.time_s = report.time_s();
  s.msg.true_coverage = report.true_coverage();
  s.msg.overlap = report.overlap();
  s.msg.path_m = report.path_m();
  return s;
}

Sample<ByeMsg> ToDds(const wire::Bye& bye, std::string_view robot, Order order) {
  Sample<ByeMsg> s(vorex_msgs_msg_dds__Bye__desc);
  s.msg.robot_name = Dup(robot);
  s.msg.seq = order.seq;
  s.msg.observations_before = order.observations_before;
  s.msg.reason = Dup(bye.reason());
  return s;
}

wire::ClientMessage FromDds(const HelloMsg& m) {
  wire::ClientMessage out;
  SetHello(out.mutable_hello(), m);
  SetPose2(out.mutable_hello()->mutable_start_pose(), m.start_pose);
  return out;
}

wire::ClientMessage FromDds(const GoalRequestMsg& m) {
  wire::ClientMessage out;
  out.mutable_goal_request()->set_robot_id(m.robot_id);
  out.mutable_goal_request()->set_stamp_s(m.stamp_s);
  return out;
}

wire::ClientMessage FromDds(const GoalOutcomeMsg& m) {
  wire::ClientMessage out;
  wire::GoalOutcome* outcome = out.mutable_goal_outcome();
  outcome->set_robot_id(m.robot_id);
  outcome->set_status(static_cast<wire::GoalOutcome::Status>(static_cast<int>(m.status)));
  outcome->set_stamp_s(m.stamp_s);
  return out;
}

wire::ClientMessage FromDds(const EpisodeReportMsg& m) {
  wire::ClientMessage out;
  wire::EpisodeReport* report = out.mutable_report();
  report->set_robot_id(m.robot_id);
  report->set_end(static_cast<wire::EpisodeReport::End>(static_cast<int>(m.end)));
  report->set_steps(m.steps);
  report->set_time_s(m.time_s);
  report->set_true_coverage(m.true_coverage);
  report->set_overlap(m.overlap);
  report->set_path_m(m.path_m);
  return out;
}

wire::ClientMessage FromDds(const ByeMsg& m) {
  wire::ClientMessage out;
  out.mutable_bye()->set_reason(Str(m.reason));
  return out;
}

ObservationSamples ToDds(const wire::Observation& observation, std::string_view robot,
                         std::string_view pose_frame) {
  ObservationSamples out{Sample<LaserScanMsg>(sensor_msgs_msg_dds__LaserScan__desc),
                         Sample<PoseStampedMsg>(geometry_msgs_msg_dds__PoseStamped__desc)};
  const TimeMsg stamp = ToTime(observation.stamp_s());
  const wire::LaserScan& scan = observation.scan();
  LaserScanMsg& s = out.scan.msg;
  s.header.stamp = stamp;
  s.header.frame_id = Dup(std::string(robot) + "/base_link");
  s.angle_min = static_cast<float>(scan.angle_min());
  const int n = scan.ranges_size();
  s.angle_max = static_cast<float>(scan.angle_min() + (n > 0 ? n - 1 : 0) * scan.angle_increment());
  s.angle_increment = static_cast<float>(scan.angle_increment());
  s.time_increment = 0.0f;
  s.scan_time = 0.0f;
  s.range_min = static_cast<float>(scan.range_min());
  s.range_max = static_cast<float>(scan.range_max());
  SetSequence(s.ranges, scan.ranges().data(), static_cast<size_t>(n));
  SetSequence(s.intensities, static_cast<const float*>(nullptr), 0);

  PoseStampedMsg& p = out.pose.msg;
  p.header.stamp = stamp;
  p.header.frame_id = Dup(pose_frame);
  p.pose.position.x = observation.pose().x();
  p.pose.position.y = observation.pose().y();
  p.pose.position.z = 0.0;
  p.pose.orientation = YawToQuaternion(observation.pose().yaw());
  return out;
}

wire::Observation FromDds(const LaserScanMsg& scan, const PoseStampedMsg& pose, uint32_t robot_id,
                          const std::optional<wire::LidarSpec>& declared) {
  wire::Observation out;
  out.set_robot_id(robot_id);
  out.set_stamp_s(FromTime(scan.header.stamp));
  out.mutable_pose()->set_x(pose.pose.position.x);
  out.mutable_pose()->set_y(pose.pose.position.y);
  out.mutable_pose()->set_yaw(QuaternionToYaw(pose.pose.orientation));
  wire::LaserScan* s = out.mutable_scan();
  std::optional<double> angle_min, increment, range_min, range_max;
  if (declared) {
    angle_min = declared->angle_min();
    if (declared->beams() > 0) increment = 2.0 * std::numbers::pi / declared->beams();
    range_min = declared->range_min();
    range_max = declared->range_max();
  }
  s->set_angle_min(Restore(scan.angle_min, angle_min));
  s->set_angle_increment(Restore(scan.angle_increment, increment));
  s->set_range_min(Restore(scan.range_min, range_min));
  s->set_range_max(Restore(scan.range_max, range_max));
  s->mutable_ranges()->Reserve(static_cast<int>(scan.ranges._length));
  for (uint32_t i = 0; i < scan.ranges._length; ++i) s->add_ranges(scan.ranges._buffer[i]);
  return out;
}

// ---------------------------------------------------------------------------------------
// Server -> robot.

Sample<WelcomeMsg> ToDds(const wire::Welcome& welcome, const Address& to) {
  Sample<WelcomeMsg> s(vorex_msgs_msg_dds__Welcome__desc);
  SetAddress(s.msg, to);
  s.msg.robot_id = welcome.robot_id();
  s.msg.run_id = welcome.run_id();
  s.msg.episode_id = welcome.episode_id();
  s.msg.protocol_version = welcome.protocol_version();
  SetGeometry(s.msg.merged_map, welcome.has_map(), welcome.map());
  s.msg.max_frame_bytes = welcome.max_frame_bytes();
  s.msg.silence_timeout_s = welcome.silence_timeout_s();
  s.msg.strategy = Dup(welcome.strategy());
  return s;
}

Sample<GoalMsg> ToDds(const wire::Goal& goal, const Address& to) {
  Sample<GoalMsg> s(vorex_msgs_msg_dds__Goal__desc);
  SetGoal(s.msg, goal, to);
  if (!goal.has_target()) {
    // The type stays version 1's (a member more would not match an older peer's final type):
    // a Goal without target, whose "target" older peers ignore, carries the no-target reason
    // in target.x and the cell kind in target.y, as their wire enum values.
    s.msg.target = {static_cast<double>(goal.no_target_reason()),
                    static_cast<double>(goal.cell_kind()), 0.0};
  }
  return s;
}

Sample<ErrorMsg> ToDds(const wire::Error& error, const Address& to) {
  Sample<ErrorMsg> s(vorex_msgs_msg_dds__Error__desc);
  SetAddress(s.msg, to);
  s.msg.code = static_cast<uint32_t>(error.code());
  s.msg.message = Dup(error.message());
  return s;
}

Sample<ServerByeMsg> ToDds(const wire::Bye& bye, const Address& to) {
  Sample<ServerByeMsg> s(vorex_msgs_msg_dds__ServerBye__desc);
  SetAddress(s.msg, to);
  s.msg.reason = Dup(bye.reason());
  return s;
}

Sample<PoseStampedMsg> GoalPose(const wire::Goal& goal, std::string_view robot) {
  Sample<PoseStampedMsg> s(geometry_msgs_msg_dds__PoseStamped__desc);
  s.msg.header.stamp = TimeMsg{0, 0};
  const bool odom = goal.has_odom_target() || goal.frame() == wire::Goal::ODOM;
  const wire::Pose2& target = goal.has_odom_target() ? goal.odom_target() : goal.target();
  s.msg.header.frame_id = Dup(odom ? OdomFrame(robot) : kMapFrame);
  s.msg.pose.position.x = target.x();
  s.msg.pose.position.y = target.y();
  s.msg.pose.position.z = 0.0;
  s.msg.pose.orientation = YawToQuaternion(target.yaw());
  return s;
}

wire::ServerMessage FromDds(const WelcomeMsg& m) {
  wire::ServerMessage out;
  wire::Welcome* welcome = out.mutable_welcome();
  welcome->set_robot_id(m.robot_id);
  welcome->set_run_id(m.run_id);
  welcome->set_episode_id(m.episode_id);
  welcome->set_protocol_version(m.protocol_version);
  if (m.merged_map.is_set) SetGeometry(welcome->mutable_map(), m.merged_map);
  welcome->set_max_frame_bytes(m.max_frame_bytes);
  welcome->set_silence_timeout_s(m.silence_timeout_s);
  welcome->set_strategy(Str(m.strategy));
  return out;
}

wire::ServerMessage FromDds(const GoalMsg& m) {
  wire::ServerMessage out;
  wire::Goal* goal = out.mutable_goal();
  SetGoal(goal, m);
  if (!m.has_target) {
    // See ToDds: the reason and the cell kind, 0 (unspecified, none) from an older server.
    const auto code = [](double v) -> int {
      return std::isfinite(v) && v >= 0.0 && v <= 1000.0 && v == std::floor(v) ? static_cast<int>(v)
                                                                               : 0;
    };
    const int reason = code(m.target.x);
    if (wire::Goal::NoTargetReason_IsValid(reason)) {
      goal->set_no_target_reason(static_cast<wire::Goal::NoTargetReason>(reason));
    }
    const int kind = code(m.target.y);
    if (wire::Goal::CellKind_IsValid(kind)) {
      goal->set_cell_kind(static_cast<wire::Goal::CellKind>(kind));
    }
  }
  return out;
}

wire::ServerMessage FromDds(const ErrorMsg& m) {
  wire::ServerMessage out;
  out.mutable_error()->set_code(static_cast<wire::Error::Code>(static_cast<int>(m.code)));
  out.mutable_error()->set_message(Str(m.message));
  return out;
}

wire::ServerMessage FromDds(const ServerByeMsg& m) {
  wire::ServerMessage out;
  out.mutable_bye()->set_reason(Str(m.reason));
  return out;
}

bool AddressedTo(const char* robot_name, const uint8_t (&participant_guid)[16],
                 std::string_view robot, const Guid& participant) {
  return robot_name != nullptr && robot == robot_name &&
         std::memcmp(participant_guid, participant.data(), participant.size()) == 0;
}

// ---------------------------------------------------------------------------------------
// Odom robots.

QosPtr TfQos() {
  QosPtr qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kTfDepth);
  return qos;
}

Sample<OdomHelloMsg> OdomHello(const wire::Hello& hello, uint32_t seq, bool await_discovery) {
  Sample<OdomHelloMsg> s(vorex_msgs_msg_dds__OdomHello__desc);
  SetHello(s.msg, hello, seq, await_discovery);
  return s;
}

wire::ClientMessage FromDds(const OdomHelloMsg& m) {
  wire::ClientMessage out;
  SetHello(out.mutable_hello(), m);
  return out;
}

Sample<OdomGoalMsg> OdomGoal(const wire::Goal& goal, const Address& to) {
  Sample<OdomGoalMsg> s(vorex_msgs_msg_dds__OdomGoal__desc);
  SetGoal(s.msg, goal, to);
  s.msg.no_target_reason = static_cast<uint32_t>(goal.no_target_reason());
  s.msg.cell_kind = static_cast<uint32_t>(goal.cell_kind());
  s.msg.frame = static_cast<uint32_t>(goal.frame());
  s.msg.has_odom_target = goal.has_odom_target();
  SetPose2(s.msg.odom_target, goal.odom_target());
  return s;
}

wire::ServerMessage FromDds(const OdomGoalMsg& m) {
  wire::ServerMessage out;
  wire::Goal* goal = out.mutable_goal();
  SetGoal(goal, m);
  // Any value goes on, as over TCP: the robot's checks (wire::FromWire) answer one it does not
  // know.
  goal->set_no_target_reason(
      static_cast<wire::Goal::NoTargetReason>(static_cast<int>(m.no_target_reason)));
  goal->set_cell_kind(static_cast<wire::Goal::CellKind>(static_cast<int>(m.cell_kind)));
  goal->set_frame(static_cast<wire::Goal::Frame>(static_cast<int>(m.frame)));
  if (m.has_odom_target) SetPose2(goal->mutable_odom_target(), m.odom_target);
  return out;
}

Sample<MapAlignmentMsg> ToDds(const wire::MapAlignment& alignment, const Address& to) {
  Sample<MapAlignmentMsg> s(vorex_msgs_msg_dds__MapAlignment__desc);
  SetAddress(s.msg, to);
  s.msg.robot_id = alignment.robot_id();
  s.msg.aligned = alignment.aligned();
  s.msg.has_map_from_odom = alignment.has_map_from_odom();
  SetPose2(s.msg.map_from_odom, alignment.map_from_odom());
  s.msg.score = alignment.score();
  s.msg.agreement = alignment.agreement();
  s.msg.revision = alignment.revision();
  s.msg.stamp_s = alignment.stamp_s();
  s.msg.reason = Dup(alignment.reason());
  return s;
}

wire::ServerMessage FromDds(const MapAlignmentMsg& m) {
  wire::ServerMessage out;
  wire::MapAlignment* alignment = out.mutable_alignment();
  alignment->set_robot_id(m.robot_id);
  alignment->set_aligned(m.aligned);
  if (m.has_map_from_odom) SetPose2(alignment->mutable_map_from_odom(), m.map_from_odom);
  alignment->set_score(m.score);
  alignment->set_agreement(m.agreement);
  alignment->set_revision(m.revision);
  alignment->set_stamp_s(m.stamp_s);
  alignment->set_reason(Str(m.reason));
  return out;
}

Sample<TFMessageMsg> MapToOdomTf(const wire::MapAlignment& alignment, std::string_view robot,
                                 std::optional<TimeMsg> stamp) {
  Sample<TFMessageMsg> s(tf2_msgs_msg_dds__TFMessage__desc);
  TransformStampedMsg t{};
  t.header.stamp = stamp.value_or(ToTime(alignment.stamp_s()));
  t.header.frame_id = Dup(kMapFrame);
  t.child_frame_id = Dup(OdomFrame(robot));
  const wire::Pose2& pose = alignment.map_from_odom();
  t.transform.translation = {pose.x(), pose.y(), 0.0};
  t.transform.rotation = YawToQuaternion(pose.yaw());
  // The sequence owns the strings now (dds_sample_free frees them with it).
  SetSequence(s.msg.transforms, &t, 1);
  return s;
}

Sample<OccupancyGridMsg> ToDds(const OccupancyGrid& map, double stamp_s) {
  Sample<OccupancyGridMsg> s(nav_msgs_msg_dds__OccupancyGrid__desc);
  OccupancyGridMsg& m = s.msg;
  m.header.stamp = ToTime(stamp_s);
  m.header.frame_id = Dup("map");
  const GridGeometry& g = map.geometry();
  m.info.map_load_time = m.header.stamp;
  m.info.resolution = static_cast<float>(g.resolution());
  m.info.width = static_cast<uint32_t>(g.width());
  m.info.height = static_cast<uint32_t>(g.height());
  m.info.origin.position.x = g.origin().x;
  m.info.origin.position.y = g.origin().y;
  m.info.origin.position.z = 0.0;
  m.info.origin.orientation = QuaternionMsg{0.0, 0.0, 0.0, 1.0};
  SetSequence(m.data, map.data().data(), map.data().size());
  return s;
}

std::optional<OccupancyGrid> FromDds(const OccupancyGridMsg& m) {
  const uint64_t cells = uint64_t{m.info.width} * m.info.height;
  if (!(m.info.resolution > 0.0f) || cells != m.data._length ||
      m.info.width > static_cast<uint32_t>(std::numeric_limits<int>::max()) ||
      m.info.height > static_cast<uint32_t>(std::numeric_limits<int>::max())) {
    return std::nullopt;
  }
  GridGeometry geometry(m.info.resolution, {m.info.origin.position.x, m.info.origin.position.y},
                        {static_cast<int>(m.info.width), static_cast<int>(m.info.height)});
  std::vector<int8_t> data(m.data._buffer, m.data._buffer + m.data._length);
  return OccupancyGrid(geometry, std::move(data));
}

QosPtr EventsQos() {
  QosPtr qos = SessionQos();
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kEventsDepth);
  dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  return qos;
}

Sample<OperatorCommandMsg> ToDds(const wire::OperatorCommand& command, std::string_view token,
                                 std::string_view client_name) {
  Sample<OperatorCommandMsg> s(vorex_msgs_msg_dds__OperatorCommand__desc);
  s.msg.operator_token = Dup(token);
  s.msg.client_name = Dup(client_name);
  s.msg.request_id = command.request_id();
  s.msg.action = static_cast<uint32_t>(command.action());
  s.msg.robot = Dup(command.robot());
  s.msg.target_coverage = command.target_coverage();
  return s;
}

OperatorCommandInfo FromDds(const OperatorCommandMsg& m) {
  OperatorCommandInfo info;
  info.command.set_request_id(m.request_id);
  // Any value goes on; the hub refuses one it does not know, naming it.
  info.command.set_action(static_cast<wire::OperatorCommand::Action>(static_cast<int>(m.action)));
  info.command.set_robot(Str(m.robot));
  info.command.set_target_coverage(m.target_coverage);
  info.token = Str(m.operator_token);
  info.client_name = Str(m.client_name);
  return info;
}

Sample<CommandAnswerMsg> ToDds(const wire::ServerMessage& answer, uint64_t request_id,
                               const Guid& to) {
  Sample<CommandAnswerMsg> s(vorex_msgs_msg_dds__CommandAnswer__desc);
  std::memcpy(s.msg.participant_guid, to.data(), to.size());
  s.msg.request_id = request_id;
  if (answer.has_error()) {
    s.msg.error_code = static_cast<uint32_t>(answer.error().code());
    s.msg.message = Dup(answer.error().message());
  } else {
    s.msg.error_code = 0;
    s.msg.message = Dup(answer.command_ack().message());
  }
  return s;
}

wire::ServerMessage FromDds(const CommandAnswerMsg& m) {
  wire::ServerMessage out;
  if (m.error_code == 0) {
    out.mutable_command_ack()->set_request_id(m.request_id);
    out.mutable_command_ack()->set_message(Str(m.message));
  } else {
    out.mutable_error()->set_code(static_cast<wire::Error::Code>(static_cast<int>(m.error_code)));
    out.mutable_error()->set_message(Str(m.message));
    out.mutable_error()->set_request_id(m.request_id);
  }
  return out;
}

bool AddressedTo(const CommandAnswerMsg& answer, const Guid& participant) {
  return std::memcmp(answer.participant_guid, participant.data(), participant.size()) == 0;
}

Sample<FleetEventMsg> ToDds(const wire::FleetEvent& e) {
  Sample<FleetEventMsg> s(vorex_msgs_msg_dds__FleetEvent__desc);
  s.msg.kind = static_cast<uint32_t>(e.kind());
  s.msg.stamp_s = e.stamp_s();
  s.msg.episode_id = e.episode_id();
  s.msg.robot_id = e.robot_id();
  s.msg.robot_name = Dup(e.robot_name());
  s.msg.step = e.step();
  s.msg.has_goal = e.has_goal();
  if (e.has_goal()) s.msg.goal = {e.goal().x(), e.goal().y(), e.goal().yaw()};
  s.msg.no_target_reason = static_cast<uint32_t>(e.no_target_reason());
  s.msg.outcome = static_cast<uint32_t>(e.outcome());
  s.msg.end_reason = Dup(e.end_reason());
  s.msg.known_share = e.known_share();
  s.msg.detail = Dup(e.detail());
  return s;
}

wire::FleetEvent FromDds(const FleetEventMsg& m) {
  wire::FleetEvent e;
  e.set_kind(static_cast<wire::FleetEvent::Kind>(static_cast<int>(m.kind)));
  e.set_stamp_s(m.stamp_s);
  e.set_episode_id(m.episode_id);
  e.set_robot_id(m.robot_id);
  e.set_robot_name(Str(m.robot_name));
  e.set_step(m.step);
  if (m.has_goal) {
    e.mutable_goal()->set_x(m.goal.x);
    e.mutable_goal()->set_y(m.goal.y);
    e.mutable_goal()->set_yaw(m.goal.theta);
  }
  e.set_no_target_reason(
      static_cast<wire::Goal::NoTargetReason>(static_cast<int>(m.no_target_reason)));
  e.set_outcome(static_cast<wire::GoalOutcome::Status>(static_cast<int>(m.outcome)));
  e.set_end_reason(Str(m.end_reason));
  e.set_known_share(m.known_share);
  e.set_detail(Str(m.detail));
  return e;
}

}  // namespace vorex::dds
