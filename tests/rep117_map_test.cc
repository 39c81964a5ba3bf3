// REP-117 ranges (+Inf: no return within range_max, -Inf: an object closer than range_min,
// NaN: an invalid reading) reach the merged map on both transports and mean there what REP-117
// says: +Inf clears up to range_max and marks no obstacle, -Inf and NaN leave the map as it
// was. A real DecisionHub (coordinator, "cost" strategy, no storage) behind each transport:
// TCP frames parsed as tcp_server parses them, and DDS samples as a ROS 2 LiDAR driver
// publishes them, through DdsTransport on a DDS domain of this test's own.

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <thread>

#include "proto/convert.h"
#include "proto/dds/convert.h"
#include "proto/dds/participant.h"
#include "proto/framing.h"
#include "server/dds_transport.h"
#include "server/decision_hub.h"
#include "tests/dds_domain.h"
#include "tests/dds_test_support.h"

namespace vorex {
namespace {

using namespace std::chrono_literals;
using testing::HubThread;
using testing::TakeAddressed;
using testing::WaitMatched;

constexpr auto kWait = 20s;
constexpr float kInf = std::numeric_limits<float>::infinity();

// The robot: at the centre of cell (50, 50) of a 0.1 m map, four beams (-x, -y, +x, +y) of
// range_min 0.1 m and range_max 2 m.
constexpr double kResolution = 0.1;  // [m]
constexpr double kRangeMax = 2.0;    // [m]
const Pose2 kPose{0.05, 0.05, 0.0};

wire::ClientMessage Hello(const std::string& name) {
  wire::HelloInfo h;
  h.robot_name = name;
  h.fleet_size = 1;
  h.start_pose = kPose;
  h.spec.lidar.beams = 4;
  h.spec.lidar.angle_min = -std::numbers::pi;
  h.spec.lidar.range_min = 0.1;
  h.spec.lidar.range_max = kRangeMax;
  h.map_hint = GridGeometry(kResolution, {-5.0, -5.0}, {100, 100});
  wire::ClientMessage m;
  *m.mutable_hello() = wire::ToWire(h);
  return m;
}

// Beam 0 (-x) +Inf, beam 1 (-y) -Inf, beam 2 (+x) NaN, beam 3 (+y) a wall 1 m away.
wire::ClientMessage Observation(uint32_t robot, double stamp_s) {
  wire::ClientMessage m;
  wire::Observation* o = m.mutable_observation();
  o->set_robot_id(robot);
  o->set_stamp_s(stamp_s);
  o->mutable_pose()->set_x(kPose.x);
  o->mutable_pose()->set_y(kPose.y);
  o->mutable_pose()->set_yaw(kPose.yaw);
  wire::LaserScan* s = o->mutable_scan();
  s->set_angle_min(-std::numbers::pi);
  s->set_angle_increment(std::numbers::pi / 2.0);
  s->set_range_min(0.1);
  s->set_range_max(kRangeMax);
  for (float r : {kInf, -kInf, std::numeric_limits<float>::quiet_NaN(), 1.0f}) s->add_ranges(r);
  return m;
}

constexpr int kScans = 3;  // each scan once more: three misses make a cell certainly free

// What the map says after kScans of Observation().
void ExpectRep117Map(const OccupancyGrid& map) {
  ASSERT_EQ(map.geometry().width(), 100);
  // +Inf: free from the robot up to range_max (cells 31..49 of row 50), no obstacle anywhere
  // on the row, and nothing known past range_max.
  for (int x = 31; x < 50; ++x) EXPECT_EQ(map.At({x, 50}), kFree) << "+Inf beam, cell x " << x;
  for (int x = 0; x < 50; ++x) EXPECT_NE(map.At({x, 50}), kOccupied) << "+Inf beam, cell x " << x;
  for (int x = 0; x < 29; ++x) EXPECT_EQ(map.At({x, 50}), kUnknown) << "past range_max, x " << x;
  // -Inf (too close) and NaN (invalid): nothing known along them.
  for (int y = 0; y < 49; ++y) EXPECT_EQ(map.At({50, y}), kUnknown) << "-Inf beam, cell y " << y;
  for (int x = 51; x < 100; ++x) EXPECT_EQ(map.At({x, 50}), kUnknown) << "NaN beam, cell x " << x;
  // The finite beam: free up to its hit 1 m away, the hit occupied.
  for (int y = 51; y < 60; ++y) EXPECT_EQ(map.At({50, y}), kFree) << "wall beam, cell y " << y;
  EXPECT_EQ(map.At({50, 60}), kOccupied);
}

// A session of the hub's, as tcp_server's connections are.
class Sink final : public SessionSink {
 public:
  void Send(const wire::ServerMessage& message) override { sent.push_back(message); }
  void Close() override { closed = true; }
  bool IsLoopback() const override { return true; }
  std::string Describe() const override { return "test"; }
  std::deque<wire::ServerMessage> sent;
  bool closed = false;
};

// What the TCP server hands the hub for "message": its frame, split and parsed.
wire::ClientMessage ThroughAFrame(const wire::ClientMessage& message) {
  wire::FrameDecoder decoder;
  decoder.Feed(wire::EncodeFrame(message));
  const wire::FrameResult frame = decoder.Next();
  EXPECT_EQ(frame.status, wire::FrameStatus::kFrame);
  const wire::ParsedClientMessage parsed = wire::ParseClientMessage(frame.body);
  EXPECT_EQ(parsed.status, wire::MessageStatus::kOk);
  return parsed.message;
}

TEST(Rep117MapTest, TcpObservationsWithInfAndNanRangesUpdateTheMapAsRep117Says) {
  DecisionHub hub(HubConfig{}, nullptr, std::nullopt);
  std::optional<OccupancyGrid> map;
  hub.SetMapListener([&](const OccupancyGrid& m, double) { map = m; });
  auto sink = std::make_shared<Sink>();
  const SessionId session = hub.Open(sink);
  hub.Receive(session, ThroughAFrame(Hello("rep117")));
  ASSERT_FALSE(sink->sent.empty());
  ASSERT_TRUE(sink->sent.front().has_welcome()) << sink->sent.front().DebugString();
  const uint32_t robot = sink->sent.front().welcome().robot_id();
  for (int i = 0; i < kScans; ++i) hub.Receive(session, ThroughAFrame(Observation(robot, 1.0 + i)));
  hub.Receive(session, ThroughAFrame(testing::GoalRequest(robot, 5.0)));
  ASSERT_EQ(sink->sent.size(), 2u) << sink->sent.back().DebugString();
  ASSERT_TRUE(sink->sent.back().has_goal()) << sink->sent.back().DebugString();
  EXPECT_FALSE(sink->closed);
  ASSERT_TRUE(map.has_value());
  ExpectRep117Map(*map);
}

TEST(Rep117MapTest, DdsLaserScansWithInfAndNanRangesUpdateTheMapAsRep117Says) {
  const uint32_t domain = testing::LeaseDdsDomain();
  const std::string config = std::string("file://") + VOREX_CYCLONE_LOOPBACK;
  const std::string name = "rep117_" + std::to_string(getpid());
  DecisionHub hub(HubConfig{}, nullptr, std::nullopt);
  HubThread hub_thread;
  DdsTransportOptions options;
  options.cyclone_config = config;
  options.peers_are_loopback = true;
  auto transport = std::make_unique<DdsTransport>(
      hub, domain, options, [&](std::function<void()> f) { hub_thread.Post(std::move(f)); });

  // A ROS 2 robot: plain samples on the documented topics, its messages numbered.
  dds::Participant ros(domain, config);
  const dds_entity_t p = ros.handle();
  const dds::QosPtr qos = dds::SessionQos();
  auto writer = [&](const dds_topic_descriptor_t& d, const std::string& topic) {
    return dds_create_writer(p, dds::MakeTopic(p, d, topic), qos.get(), nullptr);
  };
  const dds_entity_t hello_w = writer(vorex_msgs_msg_dds__Hello__desc, dds::kHelloTopic);
  const dds_entity_t request_w =
      writer(vorex_msgs_msg_dds__GoalRequest__desc, dds::kGoalRequestTopic);
  const dds_entity_t scan_w = writer(sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic(name));
  const dds_entity_t pose_w =
      writer(geometry_msgs_msg_dds__PoseStamped__desc, dds::PoseTopic(name));
  const dds_entity_t welcome_r =
      dds_create_reader(p, dds::MakeTopic(p, vorex_msgs_msg_dds__Welcome__desc, dds::kWelcomeTopic),
                        qos.get(), nullptr);
  const dds_entity_t goal_r = dds_create_reader(
      p, dds::MakeTopic(p, vorex_msgs_msg_dds__Goal__desc, dds::kGoalTopic), qos.get(), nullptr);
  const dds_entity_t map_r =
      dds_create_reader(p, dds::MakeTopic(p, nav_msgs_msg_dds__OccupancyGrid__desc, dds::kMapTopic),
                        dds::MapQos().get(), nullptr);
  ASSERT_TRUE(WaitMatched(hello_w, true) && WaitMatched(welcome_r, false));

  const dds::Sample<dds::HelloMsg> hello = dds::ToDds(Hello(name).hello(), 1, false);
  ASSERT_EQ(dds_write(hello_w, &hello.msg), DDS_RETCODE_OK);
  const std::optional<wire::ServerMessage> welcome =
      TakeAddressed<dds::WelcomeMsg>(welcome_r, name, ros.guid());
  ASSERT_TRUE(welcome && welcome->has_welcome()) << (welcome ? welcome->DebugString() : "none");
  const uint32_t robot = welcome->welcome().robot_id();

  ASSERT_TRUE(WaitMatched(scan_w, true) && WaitMatched(pose_w, true));
  for (int i = 0; i < kScans; ++i) {
    const dds::ObservationSamples s = dds::ToDds(Observation(robot, 1.0 + i).observation(), name);
    ASSERT_EQ(dds_write(scan_w, &s.scan.msg), DDS_RETCODE_OK);
    ASSERT_EQ(dds_write(pose_w, &s.pose.msg), DDS_RETCODE_OK);
  }
  const dds::Sample<dds::GoalRequestMsg> request =
      dds::ToDds(testing::GoalRequest(robot, 5.0).goal_request(), name, {2, kScans});
  ASSERT_EQ(dds_write(request_w, &request.msg), DDS_RETCODE_OK);
  const std::optional<wire::ServerMessage> goal =
      TakeAddressed<dds::GoalMsg>(goal_r, name, ros.guid());
  ASSERT_TRUE(goal && goal->has_goal()) << (goal ? goal->DebugString() : "none");

  // The round's map (stamped with the request's 5 s) on rt/map.
  std::optional<OccupancyGrid> map;
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  while (!map && std::chrono::steady_clock::now() < deadline) {
    dds::TakeAll<dds::OccupancyGridMsg>(
        map_r, [&](const dds::OccupancyGridMsg& m, const dds_sample_info_t& info) {
          if (info.valid_data && m.header.stamp.sec >= 5) map = dds::FromDds(m);
        });
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(map.has_value());
  ExpectRep117Map(*map);
  transport.reset();
}

}  // namespace
}  // namespace vorex
