#pragma once
// Translation between the wire messages (proto/vorex.proto) and the DDS samples of
// proto/dds/ros2_types.idl and proto/dds/vorex_msgs.idl. Pure: no entities, no I/O. Nothing is
// validated here: a DDS sample becomes the wire message it says, however wrong (a NaN pose, a
// scan of the wrong length, an unknown status), so that the server's own checks answer it
// exactly as over TCP. Nothing here throws for bad input.
//
// Fidelity (what a round trip wire -> DDS -> wire keeps):
// - ranges, positions, the vorex types' doubles and stamps: bit-identical;
// - a pose's yaw travels as a planar quaternion; YawToQuaternion picks the quaternion whose
//   QuaternionToYaw is the yaw itself whenever one exists within a few ulps (always, in the
//   tests), so yaws in [-pi, pi) come back bit-identical;
// - an Observation's stamp travels as builtin_interfaces/Time: rounded to the nanosecond;
// - a LaserScan's angle_min, angle_increment, range_min, range_max are float32 in ROS 2: they
//   come back as the robot's declared doubles (LidarSpec from its Hello, increment 2 pi /
//   beams) when they equal those in float32, else as the float32 value;
// - the merged map's resolution is float32 in nav_msgs/MapMetaData.

#include <dds/dds.h>

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include "core/occupancy_grid.h"
#include "proto/dds/participant.h"
#include "proto/dds/ros2_types.h"
#include "proto/dds/vorex_msgs.h"
#include "proto/vorex.pb.h"

namespace vorex::dds {

// The DDS topic names (ROS 2 topic "/x" is DDS topic "rt/x"); proto/README.md has the table.
inline constexpr const char* kHelloTopic = "rt/vorex/hello";
inline constexpr const char* kGoalRequestTopic = "rt/vorex/goal_request";
inline constexpr const char* kGoalOutcomeTopic = "rt/vorex/goal_outcome";
inline constexpr const char* kEpisodeReportTopic = "rt/vorex/episode_report";
inline constexpr const char* kByeTopic = "rt/vorex/bye";
inline constexpr const char* kWelcomeTopic = "rt/vorex/welcome";
inline constexpr const char* kGoalTopic = "rt/vorex/goal";
inline constexpr const char* kErrorTopic = "rt/vorex/error";
inline constexpr const char* kServerByeTopic = "rt/vorex/server_bye";
inline constexpr const char* kMapTopic = "rt/map";
std::string ScanTopic(std::string_view robot);      // "rt/<robot>/scan"
std::string PoseTopic(std::string_view robot);      // "rt/<robot>/pose"
std::string GoalPoseTopic(std::string_view robot);  // "rt/<robot>/goal_pose"

// A DDS sample that owns what its strings and sequences point to (allocated with Cyclone's
// allocator and freed with dds_sample_free). Move-only.
template <class T>
class Sample {
 public:
  explicit Sample(const dds_topic_descriptor_t& descriptor) : descriptor_(&descriptor) {
    std::memset(&msg, 0, sizeof msg);
  }
  ~Sample() { dds_sample_free(&msg, descriptor_, DDS_FREE_CONTENTS); }
  Sample(Sample&& other) noexcept : msg(other.msg), descriptor_(other.descriptor_) {
    std::memset(&other.msg, 0, sizeof other.msg);
  }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  Sample& operator=(Sample&&) = delete;

  T msg;

 private:
  const dds_topic_descriptor_t* descriptor_;
};

using TimeMsg = builtin_interfaces_msg_dds__Time_;
using QuaternionMsg = geometry_msgs_msg_dds__Quaternion_;
using PoseStampedMsg = geometry_msgs_msg_dds__PoseStamped_;
using LaserScanMsg = sensor_msgs_msg_dds__LaserScan_;
using OccupancyGridMsg = nav_msgs_msg_dds__OccupancyGrid_;
using HelloMsg = vorex_msgs_msg_dds__Hello_;
using GoalRequestMsg = vorex_msgs_msg_dds__GoalRequest_;
using GoalOutcomeMsg = vorex_msgs_msg_dds__GoalOutcome_;
using EpisodeReportMsg = vorex_msgs_msg_dds__EpisodeReport_;
using ByeMsg = vorex_msgs_msg_dds__Bye_;
using WelcomeMsg = vorex_msgs_msg_dds__Welcome_;
using GoalMsg = vorex_msgs_msg_dds__Goal_;
using ErrorMsg = vorex_msgs_msg_dds__Error_;
using ServerByeMsg = vorex_msgs_msg_dds__ServerBye_;

// ---------------------------------------------------------------------------------------
// Parts.

// [s] -> builtin_interfaces/Time, rounded to the nearest ns. A stamp that is not finite or does
// not fit (int32 seconds) becomes the invalid Time {0, 0xffffffff}, which FromTime reads as NaN,
// so that the server rejects it as it would the NaN.
TimeMsg ToTime(double stamp_s);
// [s]; NaN when nanosec >= 1e9.
double FromTime(const TimeMsg& time);
bool SameTime(const TimeMsg& a, const TimeMsg& b);

// A rotation about z by "yaw" [rad] (x = y = 0, w >= 0); see the fidelity note above.
QuaternionMsg YawToQuaternion(double yaw);
// The yaw [rad] of a quaternion, in [-pi, pi]: 2 atan2(z, w) for a planar one (x = y = 0),
// the z-y-x Euler yaw of any other.
double QuaternionToYaw(const QuaternionMsg& q);

// ---------------------------------------------------------------------------------------
// Robot -> server. The robot side numbers its messages (vorex_msgs.idl, "seq" and
// "observations_before"); the server side turns a sample back into the ClientMessage.

struct Order {
  uint32_t seq = 0;                  // 0: not ordered
  uint32_t observations_before = 0;  // 0: not held
};

Sample<HelloMsg> ToDds(const wire::Hello& hello, uint32_t seq, bool await_discovery);
Sample<GoalRequestMsg> ToDds(const wire::GoalRequest& request, std::string_view robot, Order order);
Sample<GoalOutcomeMsg> ToDds(const wire::GoalOutcome& outcome, std::string_view robot, Order order);
Sample<EpisodeReportMsg> ToDds(const wire::EpisodeReport& report, std::string_view robot,
                               Order order);
Sample<ByeMsg> ToDds(const wire::Bye& bye, std::string_view robot, Order order);

wire::ClientMessage FromDds(const HelloMsg& hello);
wire::ClientMessage FromDds(const GoalRequestMsg& request);
wire::ClientMessage FromDds(const GoalOutcomeMsg& outcome);
wire::ClientMessage FromDds(const EpisodeReportMsg& report);
wire::ClientMessage FromDds(const ByeMsg& bye);

// An Observation as the two ROS 2 samples: the scan (frame "<robot>/base_link", angle_max =
// angle_min + (n - 1) increment, no intensities) and the pose (frame "pose_frame", z = 0),
// both stamped with the observation's stamp.
struct ObservationSamples {
  Sample<LaserScanMsg> scan;
  Sample<PoseStampedMsg> pose;
};
// "pose_frame": the pose's frame_id, "map", or OdomFrame(robot) for an odom robot.
ObservationSamples ToDds(const wire::Observation& observation, std::string_view robot,
                         std::string_view pose_frame = "map");
// The Observation of a scan and the pose at its stamp (the caller pairs them), for the robot
// "robot_id" whose Hello declared "declared" (nullopt: not known, the floats are kept).
wire::Observation FromDds(const LaserScanMsg& scan, const PoseStampedMsg& pose, uint32_t robot_id,
                          const std::optional<wire::LidarSpec>& declared);

// ---------------------------------------------------------------------------------------
// Server -> robot.

struct Address {
  std::string robot;   // robot_name
  Guid participant{};  // the robot's DomainParticipant
  uint32_t seq = 0;    // the message's number among the server's messages to this robot
};

Sample<WelcomeMsg> ToDds(const wire::Welcome& welcome, const Address& to);
Sample<GoalMsg> ToDds(const wire::Goal& goal, const Address& to);
Sample<ErrorMsg> ToDds(const wire::Error& error, const Address& to);
Sample<ServerByeMsg> ToDds(const wire::Bye& bye, const Address& to);
// The goal for Nav2: stamp 0 (tf2's "latest"), the target's position and yaw in frame "map";
// an odom robot's in its own OdomFrame(robot): the odom target (the target in its odom frame
// by the estimate the goal was decided with, so that its navigation needs no map -> odom), or
// the target when the goal's frame is ODOM. Only for a goal with a target.
Sample<PoseStampedMsg> GoalPose(const wire::Goal& goal, std::string_view robot);

wire::ServerMessage FromDds(const WelcomeMsg& welcome);
wire::ServerMessage FromDds(const GoalMsg& goal);
wire::ServerMessage FromDds(const ErrorMsg& error);
wire::ServerMessage FromDds(const ServerByeMsg& bye);

// Whether a server message is addressed to (robot, participant).
bool AddressedTo(const char* robot_name, const uint8_t (&participant_guid)[16],
                 std::string_view robot, const Guid& participant);

// ---------------------------------------------------------------------------------------
// Odom robots (protocol version 2): a Hello without start_pose travels as OdomHello_ on
// rt/vorex/odom_hello, that robot's goals as OdomGoal_ on rt/vorex/odom_goal (every field of
// vorex.wire.Goal) and the server's map -> odom estimate as MapAlignment_ on rt/vorex/alignment
// and, when aligned, as tf2_msgs/TFMessage on rt/tf. Hello_ and Goal_ stay version 1's types.

inline constexpr const char* kOdomHelloTopic = "rt/vorex/odom_hello";
inline constexpr const char* kOdomGoalTopic = "rt/vorex/odom_goal";
inline constexpr const char* kAlignmentTopic = "rt/vorex/alignment";
inline constexpr const char* kTfTopic = "rt/tf";
inline constexpr const char* kMapFrame = "map";
std::string OdomFrame(std::string_view robot);  // "<robot>/odom"

using OdomHelloMsg = vorex_msgs_msg_dds__OdomHello_;
using OdomGoalMsg = vorex_msgs_msg_dds__OdomGoal_;
using MapAlignmentMsg = vorex_msgs_msg_dds__MapAlignment_;
using TFMessageMsg = tf2_msgs_msg_dds__TFMessage_;
using TransformStampedMsg = geometry_msgs_msg_dds__TransformStamped_;

// rt/tf: reliable, volatile, keep last kTfDepth, as ROS 2's tf2_ros::TransformBroadcaster
// (tf2_ros::DynamicBroadcasterQoS) publishes /tf and its TransformListener subscribes.
inline constexpr int kTfDepth = 100;
QosPtr TfQos();

// A Hello without start_pose (whatever it says otherwise) as OdomHello_.
Sample<OdomHelloMsg> OdomHello(const wire::Hello& hello, uint32_t seq, bool await_discovery);
// The Hello it says, without start_pose.
wire::ClientMessage FromDds(const OdomHelloMsg& hello);

// A Goal to an odom robot, every field.
Sample<OdomGoalMsg> OdomGoal(const wire::Goal& goal, const Address& to);
wire::ServerMessage FromDds(const OdomGoalMsg& goal);

Sample<MapAlignmentMsg> ToDds(const wire::MapAlignment& alignment, const Address& to);
wire::ServerMessage FromDds(const MapAlignmentMsg& alignment);

// The alignment of "robot" as tf: one TransformStamped, parent "map", child OdomFrame(robot),
// stamped "stamp" (nullopt: alignment.stamp_s), translation (x, y, 0), rotation the yaw about
// z. Only for an alignment with map_from_odom.
Sample<TFMessageMsg> MapToOdomTf(const wire::MapAlignment& alignment, std::string_view robot,
                                 std::optional<TimeMsg> stamp = std::nullopt);

// The merged map as nav_msgs/OccupancyGrid: frame "map", stamped "stamp_s" (also the
// map_load_time), origin orientation identity.
Sample<OccupancyGridMsg> ToDds(const OccupancyGrid& map, double stamp_s);
// The grid of a nav_msgs/OccupancyGrid (origin orientation ignored); nullopt when its size
// and data disagree or its resolution is not positive.
std::optional<OccupancyGrid> FromDds(const OccupancyGridMsg& map);

// ---------------------------------------------------------------------------------------
// The operator's side (protocol version 2) on DDS: commands on rt/vorex/command, their
// answers on rt/vorex/command_answer, the events on rt/vorex/events.

inline constexpr const char* kCommandTopic = "rt/vorex/command";
inline constexpr const char* kCommandAnswerTopic = "rt/vorex/command_answer";
inline constexpr const char* kEventsTopic = "rt/vorex/events";
// Events: reliable, transient local, keep last kEventsDepth: a subscriber that joins late (or
// whose match the server's writer learns late) gets the latest events; `ros2 topic echo`
// with its default QoS (reliable, volatile) matches it.
inline constexpr int kEventsDepth = 100;
QosPtr EventsQos();

using OperatorCommandMsg = vorex_msgs_msg_dds__OperatorCommand_;
using CommandAnswerMsg = vorex_msgs_msg_dds__CommandAnswer_;
using FleetEventMsg = vorex_msgs_msg_dds__FleetEvent_;

Sample<OperatorCommandMsg> ToDds(const wire::OperatorCommand& command, std::string_view token,
                                 std::string_view client_name);
// The command, and the token and client name it carries.
struct OperatorCommandInfo {
  wire::OperatorCommand command;
  std::string token;
  std::string client_name;
};
OperatorCommandInfo FromDds(const OperatorCommandMsg& command);

// A CommandAck or an Error (the answer to one command) for the operator "to".
Sample<CommandAnswerMsg> ToDds(const wire::ServerMessage& answer, uint64_t request_id,
                               const Guid& to);
// The answer as the ServerMessage it stands for (a command_ack, or an error with request_id).
wire::ServerMessage FromDds(const CommandAnswerMsg& answer);
// Whether the answer is addressed to "participant".
bool AddressedTo(const CommandAnswerMsg& answer, const Guid& participant);

Sample<FleetEventMsg> ToDds(const wire::FleetEvent& event);
wire::FleetEvent FromDds(const FleetEventMsg& event);

}  // namespace vorex::dds
