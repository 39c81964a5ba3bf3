// libFuzzer target: proto/dds/convert.h, the translation of received DDS samples into wire
// messages, fed as Cyclone DDS receives them.
//
// Input: one selector byte, then a sample's CDR payload (XCDR1, no encapsulation header;
// seeds: ToDds of the sample messages of proto/wire_samples.h, serialized by Cyclone). The
// selector's low bits pick the topic type (kTopics), its top bit the byte order. The payload is
// checked with Cyclone's own receive-side validation (dds_stream_normalize_data) and read into
// a sample (dds_stream_read), exactly what a DDS reader hands the server; what Cyclone refuses
// a reader never sees. The sample then goes through FromDds and, like every message the server
// takes, FromWire. A robot-to-server message must come back unchanged through ToDds and
// FromDds (convert.h: the vorex types are bit-identical over DDS).

#include <dds/ddsi/ddsi_cdrstream.h>
#include <google/protobuf/stubs/logging.h>
#include <google/protobuf/util/message_differencer.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>

#include "fuzz/fuzz_check.h"
#include "proto/convert.h"
#include "proto/dds/convert.h"
#include "proto/wire_samples.h"

namespace {

namespace wire = vorex::wire;
namespace dds = vorex::dds;

constexpr uint32_t kXcdr1 = 1;  // CDR_ENC_VERSION_1, the encoding ROS 2 and the idlc -x final
                                // types use

// Same messages: protobuf equality with NaN equal to NaN (a NaN a peer sent stays a NaN).
bool Same(const google::protobuf::Message& a, const google::protobuf::Message& b) {
  google::protobuf::util::DefaultFieldComparator comparator;
  comparator.set_treat_nan_as_equal(true);
  google::protobuf::util::MessageDifferencer differencer;
  differencer.set_field_comparator(&comparator);
  return differencer.Compare(a, b);
}

// The payload as a sample of "descriptor"'s type, or nullopt when Cyclone refuses it.
template <class T>
std::optional<dds::Sample<T>> Read(const dds_topic_descriptor_t& descriptor, const uint8_t* data,
                                   size_t size, bool bswap) {
  if (size > UINT32_MAX) return std::nullopt;
  // Normalizing byte-swaps in place: work on a copy of exactly "size" bytes, so that ASan sees
  // any read past the payload.
  auto buffer = std::make_unique<char[]>(size == 0 ? 1 : size);
  if (size > 0) std::memcpy(buffer.get(), data, size);
  uint32_t offset = 0;
  if (dds_stream_normalize_data(buffer.get(), &offset, static_cast<uint32_t>(size), bswap, kXcdr1,
                                descriptor.m_ops) == nullptr) {
    return std::nullopt;
  }
  dds::Sample<T> sample(descriptor);
  dds_istream_t in;
  dds_istream_init(&in, static_cast<uint32_t>(size), buffer.get(), kXcdr1);
  dds_stream_read(&in, reinterpret_cast<char*>(&sample.msg), descriptor.m_ops);
  dds_istream_fini(&in);
  return sample;
}

// A client message from DDS gets the server's checks, as if it had come over TCP.
void CheckClientMessage(const wire::ClientMessage& m) {
  switch (m.message_case()) {
    case wire::ClientMessage::kHello:
      (void)wire::FromWire(m.hello());
      break;
    case wire::ClientMessage::kObservation:
      (void)wire::FromWire(m.observation(), m.observation().scan().ranges_size());
      break;
    case wire::ClientMessage::kGoalRequest:
      (void)wire::FromWire(m.goal_request());
      break;
    case wire::ClientMessage::kGoalOutcome:
      (void)wire::FromWire(m.goal_outcome());
      break;
    default:
      break;
  }
}

void CheckServerMessage(const wire::ServerMessage& m) {
  switch (m.message_case()) {
    case wire::ServerMessage::kWelcome:
      (void)wire::FromWire(m.welcome());
      break;
    case wire::ServerMessage::kGoal:
      (void)wire::FromWire(m.goal());
      break;
    case wire::ServerMessage::kAlignment:
      (void)wire::FromWire(m.alignment());
      break;
    default:
      break;
  }
}

void CheckRoundTrip(const wire::ClientMessage& first, const wire::ClientMessage& again) {
  VOREX_FUZZ_CHECK(Same(first, again), "a robot message changed through ToDds and FromDds");
}

void FuzzHello(const uint8_t* data, size_t size, bool bswap) {
  auto s = Read<dds::HelloMsg>(vorex_msgs_msg_dds__Hello__desc, data, size, bswap);
  if (!s) return;
  const wire::ClientMessage m = dds::FromDds(s->msg);
  VOREX_FUZZ_CHECK(m.has_hello(), "a Hello sample that is no Hello");
  CheckClientMessage(m);
  CheckRoundTrip(m, dds::FromDds(dds::ToDds(m.hello(), s->msg.seq, s->msg.await_discovery).msg));
}

// An odom robot's Hello (protocol version 2): as Hello_, and never with a start pose.
void FuzzOdomHello(const uint8_t* data, size_t size, bool bswap) {
  auto s = Read<dds::OdomHelloMsg>(vorex_msgs_msg_dds__OdomHello__desc, data, size, bswap);
  if (!s) return;
  const wire::ClientMessage m = dds::FromDds(s->msg);
  VOREX_FUZZ_CHECK(m.has_hello() && !m.hello().has_start_pose(),
                   "an OdomHello sample that is no Hello without start pose");
  CheckClientMessage(m);
  CheckRoundTrip(m,
                 dds::FromDds(dds::OdomHello(m.hello(), s->msg.seq, s->msg.await_discovery).msg));
}

template <class T, class WireOf>
void FuzzSessionMessage(const dds_topic_descriptor_t& descriptor, const uint8_t* data, size_t size,
                        bool bswap, WireOf wire_of) {
  auto s = Read<T>(descriptor, data, size, bswap);
  if (!s) return;
  const wire::ClientMessage m = dds::FromDds(s->msg);
  CheckClientMessage(m);
  const std::string robot = s->msg.robot_name == nullptr ? "" : s->msg.robot_name;
  const dds::Order order{s->msg.seq, s->msg.observations_before};
  CheckRoundTrip(m, dds::FromDds(dds::ToDds(wire_of(m), robot, order).msg));
}

void FuzzScan(const uint8_t* data, size_t size, bool bswap) {
  auto s = Read<dds::LaserScanMsg>(sensor_msgs_msg_dds__LaserScan__desc, data, size, bswap);
  if (!s) return;
  const dds::PoseStampedMsg no_pose{};
  const wire::LidarSpec declared = wire::testing::SampleHello().hello().spec().lidar();
  for (const auto& spec : {std::optional<wire::LidarSpec>(), std::optional(declared)}) {
    wire::ClientMessage m;
    *m.mutable_observation() = dds::FromDds(s->msg, no_pose, 3, spec);
    CheckClientMessage(m);
  }
}

void FuzzPose(const uint8_t* data, size_t size, bool bswap) {
  auto s = Read<dds::PoseStampedMsg>(geometry_msgs_msg_dds__PoseStamped__desc, data, size, bswap);
  if (!s) return;
  const dds::LaserScanMsg no_scan{};
  wire::ClientMessage m;
  *m.mutable_observation() = dds::FromDds(no_scan, s->msg, 3, std::nullopt);
  CheckClientMessage(m);
  (void)dds::QuaternionToYaw(s->msg.pose.orientation);
  (void)dds::FromTime(s->msg.header.stamp);
}

template <class T>
void FuzzServerMessage(const dds_topic_descriptor_t& descriptor, const uint8_t* data, size_t size,
                       bool bswap) {
  auto s = Read<T>(descriptor, data, size, bswap);
  if (!s) return;
  CheckServerMessage(dds::FromDds(s->msg));
  (void)dds::AddressedTo(s->msg.robot_name, s->msg.participant_guid, "robot0", dds::Guid{});
}

// An odom robot's Goal and MapAlignment, and the tf of an alignment: every field comes back
// through ToDds and FromDds.
void FuzzOdomGoal(const uint8_t* data, size_t size, bool bswap) {
  auto s = Read<dds::OdomGoalMsg>(vorex_msgs_msg_dds__OdomGoal__desc, data, size, bswap);
  if (!s) return;
  const wire::ServerMessage m = dds::FromDds(s->msg);
  CheckServerMessage(m);
  const dds::Address to{"robot0", dds::Guid{}, s->msg.seq};
  VOREX_FUZZ_CHECK(Same(m, dds::FromDds(dds::OdomGoal(m.goal(), to).msg)),
                   "an odom robot's Goal changed through ToDds and FromDds");
  if (m.goal().has_target()) (void)dds::GoalPose(m.goal(), "robot0");
}

void FuzzAlignment(const uint8_t* data, size_t size, bool bswap) {
  auto s = Read<dds::MapAlignmentMsg>(vorex_msgs_msg_dds__MapAlignment__desc, data, size, bswap);
  if (!s) return;
  const wire::ServerMessage m = dds::FromDds(s->msg);
  CheckServerMessage(m);
  const dds::Address to{"robot0", dds::Guid{}, s->msg.seq};
  VOREX_FUZZ_CHECK(Same(m, dds::FromDds(dds::ToDds(m.alignment(), to).msg)),
                   "a MapAlignment changed through ToDds and FromDds");
  if (m.alignment().has_map_from_odom()) {
    const auto tf = dds::MapToOdomTf(m.alignment(), "robot0");
    VOREX_FUZZ_CHECK(tf.msg.transforms._length == 1, "a map -> odom tf of no single transform");
  }
}

void FuzzMap(const uint8_t* data, size_t size, bool bswap) {
  auto s = Read<dds::OccupancyGridMsg>(nav_msgs_msg_dds__OccupancyGrid__desc, data, size, bswap);
  if (!s) return;
  const std::optional<vorex::OccupancyGrid> grid = dds::FromDds(s->msg);
  if (!grid) return;
  const vorex::GridGeometry& g = grid->geometry();
  VOREX_FUZZ_CHECK(g.resolution() > 0.0, "a map without a positive resolution");
  VOREX_FUZZ_CHECK(static_cast<int64_t>(grid->data().size()) == g.cell_count(),
                   "map data does not match its geometry");
}

}  // namespace

// Protobuf logs every string field with invalid UTF-8 it parses; at thousands of inputs a second
// the log would cost more than the parsing. The targets check results, not logs.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t selector = data[0];
  const bool bswap = (selector & 0x80) != 0;
  const uint8_t* payload = data + 1;
  const size_t n = size - 1;
  switch ((selector & 0x7f) % 15) {
    case 0:
      FuzzHello(payload, n, bswap);
      break;
    case 1:
      FuzzSessionMessage<dds::GoalRequestMsg>(
          vorex_msgs_msg_dds__GoalRequest__desc, payload, n, bswap,
          [](const wire::ClientMessage& m) { return m.goal_request(); });
      break;
    case 2:
      FuzzSessionMessage<dds::GoalOutcomeMsg>(
          vorex_msgs_msg_dds__GoalOutcome__desc, payload, n, bswap,
          [](const wire::ClientMessage& m) { return m.goal_outcome(); });
      break;
    case 3:
      FuzzSessionMessage<dds::EpisodeReportMsg>(
          vorex_msgs_msg_dds__EpisodeReport__desc, payload, n, bswap,
          [](const wire::ClientMessage& m) { return m.report(); });
      break;
    case 4:
      FuzzSessionMessage<dds::ByeMsg>(vorex_msgs_msg_dds__Bye__desc, payload, n, bswap,
                                      [](const wire::ClientMessage& m) { return m.bye(); });
      break;
    case 5:
      FuzzScan(payload, n, bswap);
      break;
    case 6:
      FuzzPose(payload, n, bswap);
      break;
    case 7:
      FuzzServerMessage<dds::WelcomeMsg>(vorex_msgs_msg_dds__Welcome__desc, payload, n, bswap);
      break;
    case 8:
      FuzzServerMessage<dds::GoalMsg>(vorex_msgs_msg_dds__Goal__desc, payload, n, bswap);
      break;
    case 9:
      FuzzServerMessage<dds::ErrorMsg>(vorex_msgs_msg_dds__Error__desc, payload, n, bswap);
      break;
    case 10:
      FuzzServerMessage<dds::ServerByeMsg>(vorex_msgs_msg_dds__ServerBye__desc, payload, n, bswap);
      break;
    case 11:
      FuzzMap(payload, n, bswap);
      break;
    case 12:
      FuzzOdomHello(payload, n, bswap);
      break;
    case 13:
      FuzzOdomGoal(payload, n, bswap);
      break;
    default:
      FuzzAlignment(payload, n, bswap);
      break;
  }
  return 0;
}
