// DdsTransport and the DDS link in one process over loopback: a fake FleetHub (the hub's
// contract, server/fleet_hub.h, with just enough behaviour to answer) behind the transport,
// DdsLinks as robots. Every test joins a DDS domain leased for it alone
// (testing::LeaseDdsDomain, shared with the vorexd tests) with deploy/cyclonedds-loopback.xml,
// and names its robots after the pid, so that tests running at the same time (ctest -j) never
// see each other. No timing asserts: waits have generous
// deadlines and fail only when something never happens.

#include "server/dds_transport.h"

#include <fcntl.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "client/dds_link.h"
#include "proto/dds/convert.h"
#include "proto/dds/participant.h"
#include "proto/dds/vorex_msgs_v1.h"
#include "proto/framing.h"
#include "tests/dds_domain.h"
#include "tests/dds_test_support.h"

extern char** environ;

namespace vorex {
namespace {

using google::protobuf::util::MessageDifferencer;
using testing::GoalRequest;
using testing::HubThread;
using testing::TakeAddressed;
using testing::WaitMatched;
using namespace std::chrono_literals;

constexpr auto kWait = 20s;                          // for anything that must happen
constexpr std::chrono::milliseconds kReceive = 20s;  // one Link::Receive

std::string Config() { return std::string("file://") + VOREX_CYCLONE_LOOPBACK; }

// A DDS domain of this test process's own (tests/dds_domain.h, shared with the vorexd tests).
uint32_t TestDomain() { return testing::LeaseDdsDomain(); }

std::string RobotName(int i) { return "r" + std::to_string(getpid()) + "_" + std::to_string(i); }

// What the fake hub saw, in order.
struct Event {
  enum Kind { kOpen, kReceive, kClosed } kind;
  SessionId session;
  wire::ClientMessage message;
};

// A FleetHub that answers Hello with Welcome (or ALREADY_REGISTERED for a name in use),
// GoalRequest with a Goal, anything before Hello with NOT_REGISTERED, and records every call.
// Its members run on the hub's thread; the test thread reads the record through WaitFor.
class FakeHub : public FleetHub {
 public:
  SessionId Open(std::shared_ptr<SessionSink> sink) override {
    std::lock_guard lock(mutex_);
    const SessionId id = next_id_++;
    sessions_[id].sink = std::move(sink);
    Record({Event::kOpen, id, {}});
    return id;
  }

  void Receive(SessionId id, const wire::ClientMessage& message) override {
    std::lock_guard lock(mutex_);
    Record({Event::kReceive, id, message});
    auto it = sessions_.find(id);
    if (it == sessions_.end() || it->second.closed) return;
    SessionState& s = it->second;
    if (message.has_hello()) {
      const std::string& name = message.hello().robot_name();
      bool in_use = !s.name.empty();
      for (const auto& [other_id, other] : sessions_) {
        in_use = in_use || (other_id != id && !other.closed && other.name == name);
      }
      if (in_use) return Refuse(s, wire::Error::ALREADY_REGISTERED, "hello.robot_name: in use");
      s.name = name;
      s.robot = next_robot_++;
      s.odom = !message.hello().has_start_pose();
      wire::ServerMessage welcome;
      welcome.mutable_welcome()->set_robot_id(static_cast<uint32_t>(s.robot));
      welcome.mutable_welcome()->set_protocol_version(1);
      welcome.mutable_welcome()->set_run_id(7);
      s.sink->Send(welcome);
      return;
    }
    if (s.name.empty()) return Refuse(s, wire::Error::NOT_REGISTERED, "no hello yet");
    if (message.has_goal_request()) {
      wire::ServerMessage goal;
      wire::Goal* g = goal.mutable_goal();
      g->set_robot_id(static_cast<uint32_t>(s.robot));
      g->set_step(static_cast<uint32_t>(++s.step));
      g->mutable_target()->set_x(1.5 + s.step);
      g->mutable_target()->set_y(-0.25);
      g->mutable_target()->set_yaw(0.3);
      for (auto [x, y] : {std::pair{0.0, 0.0}, {4.0, 0.0}, {2.0, 3.0}}) {
        wire::Point2* p = g->add_cell();
        p->set_x(x);
        p->set_y(y);
      }
      if (s.odom) {  // an odom robot not aligned: its goal in its own odom frame
        g->set_frame(wire::Goal::ODOM);
        *g->mutable_odom_target() = g->target();
        g->set_cell_kind(wire::Goal::EUCLIDEAN);
      }
      sent_goals_.push_back(goal);
      s.sink->Send(goal);
    }
  }

  void Reject(SessionId id, wire::Error::Code code, const std::string& message) override {
    std::lock_guard lock(mutex_);
    auto it = sessions_.find(id);
    if (it != sessions_.end()) Refuse(it->second, code, message);
  }

  void Closed(SessionId id) override {
    std::lock_guard lock(mutex_);
    Record({Event::kClosed, id, {}});
    auto it = sessions_.find(id);
    if (it != sessions_.end()) it->second.closed = true;
  }

  void SetMapListener(MapListener listener) override {
    std::lock_guard lock(mutex_);
    listener_ = std::move(listener);
  }

  // On the hub's thread: "message" to the session "id" (a MapAlignment, as the hub sends one).
  void SendTo(SessionId id, const wire::ServerMessage& message) {
    std::lock_guard lock(mutex_);
    sessions_.at(id).sink->Send(message);
  }

  // The Goals the hub sent, in order.
  std::vector<wire::ServerMessage> SentGoals() {
    std::lock_guard lock(mutex_);
    return sent_goals_;
  }

  // On the hub's thread: what the hub does after a decision round.
  void PublishMap(const OccupancyGrid& map, double stamp_s) {
    MapListener listener;
    {
      std::lock_guard lock(mutex_);
      listener = listener_;
    }
    if (listener) listener(map, stamp_s);
  }

  // Waits until "pred" holds for the record; false after kWait.
  bool WaitFor(const std::function<bool(const std::vector<Event>&)>& pred) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, kWait, [&] { return pred(events_); });
  }

  std::vector<Event> Events() {
    std::lock_guard lock(mutex_);
    return events_;
  }

 private:
  struct SessionState {
    std::shared_ptr<SessionSink> sink;
    std::string name;
    int robot = -1;
    int step = 0;
    bool closed = false;
    bool odom = false;  // its Hello had no start pose
  };

  void Refuse(SessionState& s, wire::Error::Code code, const std::string& text) {
    s.sink->Send(wire::MakeError(code, text));
    s.sink->Close();
  }

  void Record(Event e) {
    events_.push_back(std::move(e));
    cv_.notify_all();
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Event> events_;
  std::map<SessionId, SessionState> sessions_;
  SessionId next_id_ = 1;
  int next_robot_ = 0;
  MapListener listener_;
  std::vector<wire::ServerMessage> sent_goals_;
};

wire::ClientMessage Hello(const std::string& name) {
  wire::ClientMessage m;
  wire::Hello* h = m.mutable_hello();
  h->set_protocol_version(1);
  h->set_robot_name(name);
  h->set_fleet_size(2);
  h->set_episode_seed(5);
  wire::RobotSpec* s = h->mutable_spec();
  s->set_radius(0.105);
  s->set_max_linear_speed(1.0);
  s->set_max_linear_accel(0.3);
  s->set_max_angular_speed(2.0);
  s->set_max_angular_accel(3.0);
  wire::LidarSpec* l = s->mutable_lidar();
  l->set_beams(720);
  l->set_angle_min(-std::numbers::pi);
  l->set_range_min(0.12);
  l->set_range_max(5.0);
  h->mutable_start_pose()->set_x(1.0);
  h->mutable_start_pose()->set_y(2.0);
  h->mutable_start_pose()->set_yaw(0.25);
  return m;
}

// An odom robot's Hello (protocol version 2, no start pose).
wire::ClientMessage OdomHello(const std::string& name) {
  wire::ClientMessage m = Hello(name);
  m.mutable_hello()->set_protocol_version(2);
  m.mutable_hello()->clear_start_pose();
  return m;
}

// A 720-beam observation whose LiDAR matches Hello(), with random ranges.
wire::ClientMessage Observation(uint32_t robot, double stamp_s, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> range(0.0f, 5.0f);
  std::uniform_real_distribution<double> coord(-20.0, 20.0);
  wire::ClientMessage m;
  wire::Observation* o = m.mutable_observation();
  o->set_robot_id(robot);
  o->set_stamp_s(stamp_s);
  o->mutable_pose()->set_x(coord(rng));
  o->mutable_pose()->set_y(coord(rng));
  o->mutable_pose()->set_yaw(coord(rng) / 20.0 * 3.0);
  wire::LaserScan* s = o->mutable_scan();
  s->set_angle_min(-std::numbers::pi);
  s->set_angle_increment(2.0 * std::numbers::pi / 720);
  s->set_range_min(0.12);
  s->set_range_max(5.0);
  for (int i = 0; i < 720; ++i) s->add_ranges(range(rng));
  return m;
}

// The hub's record of the session whose Hello named "robot" (its Receive events, in order).
std::vector<wire::ClientMessage> ReceivedBy(const std::vector<Event>& events, SessionId session) {
  std::vector<wire::ClientMessage> out;
  for (const Event& e : events) {
    if (e.kind == Event::kReceive && e.session == session) out.push_back(e.message);
  }
  return out;
}

std::optional<SessionId> SessionOf(const std::vector<Event>& events, const std::string& robot) {
  for (const Event& e : events) {
    if (e.kind == Event::kReceive && e.message.has_hello() &&
        e.message.hello().robot_name() == robot) {
      return e.session;
    }
  }
  return std::nullopt;
}

bool IsClosed(const std::vector<Event>& events, SessionId session) {
  for (const Event& e : events) {
    if (e.kind == Event::kClosed && e.session == session) return true;
  }
  return false;
}

class DdsTransportTest : public ::testing::Test {
 protected:
  DdsTransportTest() {
    DdsTransportOptions options;
    options.cyclone_config = Config();
    options.peers_are_loopback = true;
    options.log = [this](const std::string& line) {
      std::lock_guard lock(log_mutex_);
      log_.push_back(line);
    };
    transport_ = std::make_unique<DdsTransport>(
        hub_, domain_, options,
        [this](std::function<void()> f) { hub_thread_.Post(std::move(f)); });
  }

  std::unique_ptr<RobotLink> Link() {
    DdsLinkOptions options;
    options.cyclone_config = Config();
    return MakeDdsLink(domain_, options);
  }

  // A link that has said Hello as "name" (without start pose when "odom") and been welcomed;
  // its robot id in "robot".
  std::unique_ptr<RobotLink> Welcomed(const std::string& name, uint32_t* robot = nullptr,
                                      bool odom = false) {
    std::unique_ptr<RobotLink> link = Link();
    link->Send(odom ? OdomHello(name) : Hello(name));
    std::optional<wire::ServerMessage> welcome = link->Receive(kReceive);
    EXPECT_TRUE(welcome && welcome->has_welcome()) << (welcome ? welcome->DebugString() : "none");
    if (robot != nullptr && welcome) *robot = welcome->welcome().robot_id();
    return link;
  }

  SessionId WaitSession(const std::string& name) {
    std::optional<SessionId> id;
    EXPECT_TRUE(hub_.WaitFor([&](const std::vector<Event>& e) {
      id = SessionOf(e, name);
      return id.has_value();
    }));
    return id.value_or(0);
  }

  void ServeAPlainRos2Robot(bool sensor_data_scan);

  bool Logged(const std::string& text) {
    std::lock_guard lock(log_mutex_);
    return std::any_of(log_.begin(), log_.end(), [&](const std::string& line) {
      return line.find(text) != std::string::npos;
    });
  }

  const uint32_t domain_ = TestDomain();
  std::mutex log_mutex_;
  std::vector<std::string> log_;
  FakeHub hub_;
  HubThread hub_thread_;
  std::unique_ptr<DdsTransport> transport_;
};

TEST_F(DdsTransportTest, HelloIsAnsweredWithWelcomeAndReachesTheHubUnchanged) {
  const std::string name = RobotName(0);
  std::unique_ptr<RobotLink> link = Link();
  EXPECT_EQ(link->Describe(), "dds://" + std::to_string(domain_));
  link->Send(Hello(name));
  std::optional<wire::ServerMessage> welcome = link->Receive(kReceive);
  ASSERT_TRUE(welcome.has_value());
  ASSERT_TRUE(welcome->has_welcome()) << welcome->DebugString();
  EXPECT_EQ(welcome->welcome().run_id(), 7u);

  const SessionId session = WaitSession(name);
  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), session);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(MessageDifferencer::Equals(got[0], Hello(name))) << got[0].DebugString();
}

TEST_F(DdsTransportTest, ObservationArrivesAsTheSameWireMessage) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot);
  const SessionId session = WaitSession(name);
  // 12.75 s is a whole number of nanoseconds, so even the stamp is exact.
  const wire::ClientMessage sent = Observation(robot, 12.75, 1);
  link->Send(sent);
  ASSERT_TRUE(hub_.WaitFor(
      [&](const std::vector<Event>& e) { return ReceivedBy(e, session).size() == 2; }));
  const wire::ClientMessage got = ReceivedBy(hub_.Events(), session)[1];
  ASSERT_TRUE(got.has_observation()) << got.DebugString();
  EXPECT_TRUE(MessageDifferencer::Equals(got, sent));
  ASSERT_EQ(got.observation().scan().ranges_size(), 720);
  for (int i = 0; i < 720; ++i) {
    // Bit-identical, not just equal (also for the 0.0 of an invalid reading).
    const float a = got.observation().scan().ranges(i), b = sent.observation().scan().ranges(i);
    EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << i;
  }
}

TEST_F(DdsTransportTest, GoalReachesTheLinkAndNav2sGoalPose) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot);
  link->Send(Observation(robot, 1.0, 2));
  link->Send(GoalRequest(robot, 1.0));
  std::optional<wire::ServerMessage> goal = link->Receive(kReceive);
  ASSERT_TRUE(goal.has_value());
  ASSERT_TRUE(goal->has_goal()) << goal->DebugString();
  EXPECT_EQ(goal->goal().step(), 1u);
  EXPECT_EQ(goal->goal().target().x(), 2.5);
  EXPECT_EQ(goal->goal().target().yaw(), 0.3);
  EXPECT_EQ(goal->goal().cell_size(), 3);

  // A Nav2 stack joining now still gets the goal: rt/<robot>/goal_pose is transient local.
  dds::Participant nav2(domain_, Config());
  const dds_entity_t topic = dds::MakeTopic(nav2.handle(), geometry_msgs_msg_dds__PoseStamped__desc,
                                            dds::GoalPoseTopic(name));
  const dds_entity_t reader =
      dds_create_reader(nav2.handle(), topic, dds::GoalPoseQos().get(), nullptr);
  ASSERT_GT(reader, 0);
  bool got = false;
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  while (!got && std::chrono::steady_clock::now() < deadline) {
    dds::TakeAll<dds::PoseStampedMsg>(
        reader, [&](const dds::PoseStampedMsg& m, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          EXPECT_STREQ(m.header.frame_id, "map");
          EXPECT_EQ(m.pose.position.x, 2.5);
          EXPECT_EQ(m.pose.position.y, -0.25);
          EXPECT_EQ(dds::QuaternionToYaw(m.pose.orientation), 0.3);
          got = true;
        });
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(got);
}

TEST_F(DdsTransportTest, MapIsTransientLocalForALateReader) {
  OccupancyGrid map(GridGeometry(0.05, {-2.0, -1.0}, {40, 30}), kUnknown);
  for (int x = 0; x < 40; ++x) map.Set({x, 3}, kOccupied);
  map.Set({5, 5}, kFree);
  hub_thread_.Post([&] { hub_.PublishMap(map, 3.5); });
  // The map was handed to the transport before the hub answered this Hello, and the transport
  // writes what it is handed in order: once welcomed, the map is out.
  std::unique_ptr<RobotLink> link = Welcomed(RobotName(0));

  dds::Participant late(domain_, Config());
  const dds_entity_t topic =
      dds::MakeTopic(late.handle(), nav_msgs_msg_dds__OccupancyGrid__desc, dds::kMapTopic);
  const dds_entity_t reader = dds_create_reader(late.handle(), topic, dds::MapQos().get(), nullptr);
  ASSERT_GT(reader, 0);
  std::optional<OccupancyGrid> got;
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  while (!got && std::chrono::steady_clock::now() < deadline) {
    dds::TakeAll<dds::OccupancyGridMsg>(
        reader, [&](const dds::OccupancyGridMsg& m, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          EXPECT_STREQ(m.header.frame_id, "map");
          EXPECT_EQ(m.header.stamp.sec, 3);
          EXPECT_EQ(m.header.stamp.nanosec, 500000000u);
          got = dds::FromDds(m);
        });
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->data(), map.data());
  EXPECT_EQ(got->geometry().width(), 40);
  EXPECT_EQ(got->geometry().origin().x, -2.0);
}

// The hub's estimate of map -> odom for "robot", revision "revision"; without a transform when
// not "aligned".
wire::ServerMessage Alignment(uint32_t robot, bool aligned, uint32_t revision) {
  wire::ServerMessage m;
  wire::MapAlignment* a = m.mutable_alignment();
  a->set_robot_id(robot);
  a->set_aligned(aligned);
  if (aligned) {
    a->mutable_map_from_odom()->set_x(3.25 + revision);
    a->mutable_map_from_odom()->set_y(-1.5);
    a->mutable_map_from_odom()->set_yaw(0.75);
  }
  a->set_score(0.8125);
  a->set_agreement(0.9375);
  a->set_revision(revision);
  a->set_stamp_s(10.5 + revision);
  a->set_reason(aligned ? "matched" : "undone: contradicted");
  return m;
}

TEST_F(DdsTransportTest, AnOdomRobotIsServedWithoutStartPoseAndItsGoalsSayTheirFrame) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot, /*odom=*/true);
  const SessionId session = WaitSession(name);
  const wire::ClientMessage observation = Observation(robot, 1.0, 3);
  link->Send(observation);
  link->Send(GoalRequest(robot, 1.0));
  std::optional<wire::ServerMessage> goal = link->Receive(kReceive);
  ASSERT_TRUE(goal && goal->has_goal()) << (goal ? goal->DebugString() : "none");
  // Every field of the hub's Goal, the frame and the odom target among them.
  const std::vector<wire::ServerMessage> sent = hub_.SentGoals();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_TRUE(MessageDifferencer::Equals(*goal, sent[0])) << goal->DebugString();
  EXPECT_EQ(goal->goal().frame(), wire::Goal::ODOM);
  EXPECT_TRUE(goal->goal().has_odom_target());

  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), session);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_TRUE(MessageDifferencer::Equals(got[0], OdomHello(name))) << got[0].DebugString();
  EXPECT_FALSE(got[0].hello().has_start_pose());
  EXPECT_TRUE(MessageDifferencer::Equals(got[1], observation));
  EXPECT_TRUE(got[2].has_goal_request());

  // Nav2's goal is the odom target, in the robot's odom frame.
  dds::Participant nav2(domain_, Config());
  const dds_entity_t reader =
      dds_create_reader(nav2.handle(),
                        dds::MakeTopic(nav2.handle(), geometry_msgs_msg_dds__PoseStamped__desc,
                                       dds::GoalPoseTopic(name)),
                        dds::GoalPoseQos().get(), nullptr);
  ASSERT_GT(reader, 0);
  std::string frame;
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  while (frame.empty() && std::chrono::steady_clock::now() < deadline) {
    dds::TakeAll<dds::PoseStampedMsg>(
        reader, [&](const dds::PoseStampedMsg& m, const dds_sample_info_t& info) {
          if (info.valid_data) frame = m.header.frame_id;
        });
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(frame, name + "/odom");
}

TEST_F(DdsTransportTest, AMapAlignmentReachesTheOdomRobotAsTheSameServerMessage) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot, /*odom=*/true);
  const SessionId session = WaitSession(name);
  for (const wire::ServerMessage& sent : {Alignment(robot, true, 1), Alignment(robot, false, 2)}) {
    hub_thread_.Post([&, sent] { hub_.SendTo(session, sent); });
    const std::optional<wire::ServerMessage> got = link->Receive(kReceive);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(MessageDifferencer::Equals(*got, sent)) << got->DebugString();
  }
  // The session goes on in order.
  link->Send(GoalRequest(robot, 2.0));
  const std::optional<wire::ServerMessage> goal = link->Receive(kReceive);
  ASSERT_TRUE(goal && goal->has_goal()) << (goal ? goal->DebugString() : "none");
}

// One transform of a TFMessage on rt/tf, as a ROS 2 reader decodes it.
struct Tf {
  std::string parent, child;
  int32_t sec = 0;
  uint32_t nanosec = 0;
  double x = 0, y = 0, z = 0, yaw = 0;
  dds::QuaternionMsg q{};
};

// RViz's tf2_ros::TransformListener: a reader of rt/tf with tf2_ros::DynamicListenerQoS
// (reliable, volatile, keep last 100), matched with the server's writer.
class TfListener {
 public:
  explicit TfListener(uint32_t domain) : participant_(domain, Config()) {
    dds::QosPtr qos(dds_create_qos());
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 100);
    const dds_entity_t p = participant_.handle();
    reader_ = dds_create_reader(p, dds::MakeTopic(p, tf2_msgs_msg_dds__TFMessage__desc, "rt/tf"),
                                qos.get(), nullptr);
  }

  bool Matched() const { return reader_ > 0 && WaitMatched(reader_, false); }

  // Every transform received so far, once there are at least "n" (or after kWait).
  const std::vector<Tf>& AtLeast(size_t n) {
    const auto deadline = std::chrono::steady_clock::now() + kWait;
    while (tfs_.size() < n && std::chrono::steady_clock::now() < deadline) {
      dds::TakeAll<dds::TFMessageMsg>(
          reader_, [&](const dds::TFMessageMsg& m, const dds_sample_info_t& info) {
            if (!info.valid_data) return;
            for (uint32_t i = 0; i < m.transforms._length; ++i) {
              const dds::TransformStampedMsg& t = m.transforms._buffer[i];
              tfs_.push_back({t.header.frame_id, t.child_frame_id, t.header.stamp.sec,
                              t.header.stamp.nanosec, t.transform.translation.x,
                              t.transform.translation.y, t.transform.translation.z,
                              dds::QuaternionToYaw(t.transform.rotation), t.transform.rotation});
            }
          });
      std::this_thread::sleep_for(10ms);
    }
    return tfs_;
  }

 private:
  dds::Participant participant_;
  dds_entity_t reader_ = 0;
  std::vector<Tf> tfs_;
};

// Whether "tf" is Alignment(robot, true, revision)'s transform of "robot" at sec.nanosec.
void ExpectAlignmentTf(const Tf& tf, const std::string& robot, uint32_t revision, int32_t sec,
                       uint32_t nanosec) {
  EXPECT_EQ(tf.parent, "map");
  EXPECT_EQ(tf.child, robot + "/odom");
  EXPECT_EQ(tf.sec, sec);
  EXPECT_EQ(tf.nanosec, nanosec);
  EXPECT_EQ(tf.x, 3.25 + revision);
  EXPECT_EQ(tf.y, -1.5);
  EXPECT_EQ(tf.z, 0.0);
  EXPECT_EQ(tf.yaw, 0.75);
  EXPECT_EQ(tf.q.x, 0.0);
  EXPECT_EQ(tf.q.y, 0.0);
  EXPECT_NEAR(tf.q.z, std::sin(0.375), 1e-15);
  EXPECT_NEAR(tf.q.w, std::cos(0.375), 1e-15);
}

// rt/tf as a ROS 2 reader (RViz's tf listener) gets it: map -> <robot>/odom at each aligned
// MapAlignment's stamp, and again at each later observation's, none while not aligned. One
// writer writes them all, in order.
TEST_F(DdsTransportTest, AnAlignmentIsOnTfAsRos2ReadsItAndLaterObservationsRestampIt) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot, /*odom=*/true);
  const SessionId session = WaitSession(name);
  TfListener rviz(domain_);
  ASSERT_TRUE(rviz.Matched());
  auto send_alignment = [&](bool aligned, uint32_t revision) {
    const wire::ServerMessage sent = Alignment(robot, aligned, revision);
    hub_thread_.Post([&, sent] { hub_.SendTo(session, sent); });
    ASSERT_TRUE(link->Receive(kReceive).has_value());
  };
  auto observe = [&](double stamp_s, size_t received) {
    link->Send(Observation(robot, stamp_s, received));
    ASSERT_TRUE(hub_.WaitFor(
        [&](const std::vector<Event>& e) { return ReceivedBy(e, session).size() == received; }));
  };
  observe(5.0, 2);  // before any alignment: no tf
  send_alignment(true, 1);
  observe(20.25, 3);
  send_alignment(false, 2);
  observe(21.5, 4);  // not aligned any more: no tf
  send_alignment(true, 3);
  const std::vector<Tf>& tfs = rviz.AtLeast(3);
  ASSERT_EQ(tfs.size(), 3u);
  ExpectAlignmentTf(tfs[0], name, 1, 11, 500000000u);
  ExpectAlignmentTf(tfs[1], name, 1, 20, 250000000u);
  ExpectAlignmentTf(tfs[2], name, 3, 13, 500000000u);
}

// A type as a robot built against another IDL has it: "d"'s members (its serialization and
// XTypes type information) under the type name "name" it has on the wire. Not movable: the
// descriptor points to the name.
class ForeignType {
 public:
  ForeignType(const dds_topic_descriptor_t& d, std::string name)
      : name_(std::move(name)), descriptor_{d.m_size,       d.m_align,
                                            d.m_flagset,    d.m_nkeys,
                                            name_.c_str(),  d.m_keys,
                                            d.m_nops,       d.m_ops,
                                            d.m_meta,       d.type_information,
                                            d.type_mapping, d.restrict_data_representation} {}
  ForeignType(const ForeignType&) = delete;
  ForeignType& operator=(const ForeignType&) = delete;
  const dds_topic_descriptor_t& operator*() const { return descriptor_; }

 private:
  std::string name_;
  dds_topic_descriptor_t descriptor_;
};

TEST_F(DdsTransportTest, AVersion1RobotBuiltAgainstTheOldTypesIsServedAsBefore) {
  // The robot's types are protocol version 1's (proto/dds/testdata/vorex_msgs_v1.idl, frozen,
  // whose module vorex_msgs_v1 is vorex_msgs on the wire), its samples filled field by field
  // as such a robot does.
  const std::string name = RobotName(0);
  dds::Participant old_robot(domain_, Config());
  const dds_entity_t p = old_robot.handle();
  const dds::QosPtr qos = dds::SessionQos();
  std::deque<ForeignType> types;  // outliving the topics
  auto v1 = [&](const dds_topic_descriptor_t& d, const std::string& topic) {
    const std::string frozen = d.m_typename;  // "vorex_msgs_v1::msg::dds_::Hello_"
    types.emplace_back(d, "vorex_msgs" + frozen.substr(frozen.find("::")));
    return dds::MakeTopic(p, *types.back(), topic);
  };
  auto writer = [&](dds_entity_t topic) { return dds_create_writer(p, topic, qos.get(), nullptr); };
  auto reader = [&](dds_entity_t topic) { return dds_create_reader(p, topic, qos.get(), nullptr); };
  const dds_entity_t hello_w = writer(v1(vorex_msgs_v1_msg_dds__Hello__desc, dds::kHelloTopic));
  const dds_entity_t request_w =
      writer(v1(vorex_msgs_v1_msg_dds__GoalRequest__desc, dds::kGoalRequestTopic));
  const dds_entity_t welcome_r =
      reader(v1(vorex_msgs_v1_msg_dds__Welcome__desc, dds::kWelcomeTopic));
  const dds_entity_t goal_r = reader(v1(vorex_msgs_v1_msg_dds__Goal__desc, dds::kGoalTopic));
  // The rest of what its Hello's await_discovery says it has: the server answers once it has
  // discovered them all, so that nothing it writes is lost to discovery.
  const dds_entity_t outcome_w =
      writer(v1(vorex_msgs_v1_msg_dds__GoalOutcome__desc, dds::kGoalOutcomeTopic));
  const dds_entity_t bye_w = writer(v1(vorex_msgs_v1_msg_dds__Bye__desc, dds::kByeTopic));
  const dds_entity_t error_r = reader(v1(vorex_msgs_v1_msg_dds__Error__desc, dds::kErrorTopic));
  const dds_entity_t server_bye_r =
      reader(v1(vorex_msgs_v1_msg_dds__ServerBye__desc, dds::kServerByeTopic));
  const dds_entity_t scan_w =
      writer(dds::MakeTopic(p, sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic(name)));
  const dds_entity_t pose_w =
      writer(dds::MakeTopic(p, geometry_msgs_msg_dds__PoseStamped__desc, dds::PoseTopic(name)));
  for (dds_entity_t endpoint : {outcome_w, bye_w, scan_w, pose_w, error_r, server_bye_r}) {
    ASSERT_GT(endpoint, 0);
  }
  for (auto [endpoint, is_writer] :
       {std::pair{hello_w, true}, {request_w, true}, {welcome_r, false}, {goal_r, false}}) {
    ASSERT_GT(endpoint, 0);
    ASSERT_TRUE(WaitMatched(endpoint, is_writer));
  }

  const wire::ClientMessage hello = Hello(name);
  const wire::RobotSpec& spec = hello.hello().spec();
  std::string robot_name = name, token;
  vorex_msgs_v1_msg_dds__Hello_ h{};
  h.robot_name = robot_name.data();
  h.seq = 0;
  h.protocol_version = 1;
  h.fleet_token = token.data();
  h.spec = {spec.radius(),
            spec.max_linear_speed(),
            spec.max_linear_accel(),
            spec.max_angular_speed(),
            spec.max_angular_accel(),
            {spec.lidar().beams(), spec.lidar().angle_min(), spec.lidar().range_min(),
             spec.lidar().range_max(), spec.lidar().range_noise_stddev()}};
  h.start_pose = {1.0, 2.0, 0.25};
  h.fleet_size = 2;
  h.episode_seed = 5;
  h.await_discovery = true;
  ASSERT_EQ(dds_write(hello_w, &h), DDS_RETCODE_OK);
  uint32_t robot = 0;
  bool welcomed = false;
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  while (!welcomed && std::chrono::steady_clock::now() < deadline) {
    dds::TakeAll<vorex_msgs_v1_msg_dds__Welcome_>(
        welcome_r, [&](const vorex_msgs_v1_msg_dds__Welcome_& w, const dds_sample_info_t& info) {
          if (!info.valid_data || name != w.robot_name) return;
          robot = w.robot_id;
          EXPECT_EQ(w.run_id, 7u);
          welcomed = true;
        });
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(welcomed);
  const SessionId session = WaitSession(name);
  // The hub got the Hello a version-1 robot says over TCP, every field.
  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), session);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(MessageDifferencer::Equals(got[0], hello)) << got[0].DebugString();

  vorex_msgs_v1_msg_dds__GoalRequest_ request{};
  request.robot_name = robot_name.data();
  request.robot_id = robot;
  request.stamp_s = 1.0;
  ASSERT_EQ(dds_write(request_w, &request), DDS_RETCODE_OK);
  bool goal = false;
  while (!goal && std::chrono::steady_clock::now() < deadline) {
    dds::TakeAll<vorex_msgs_v1_msg_dds__Goal_>(
        goal_r, [&](const vorex_msgs_v1_msg_dds__Goal_& g, const dds_sample_info_t& info) {
          if (!info.valid_data || name != g.robot_name) return;
          EXPECT_EQ(g.robot_id, robot);
          EXPECT_EQ(g.step, 1u);
          EXPECT_TRUE(g.has_target);
          EXPECT_EQ(g.target.x, 2.5);
          EXPECT_EQ(g.target.y, -0.25);
          EXPECT_EQ(g.target.theta, 0.3);
          EXPECT_EQ(g.cell._length, 3u);
          goal = true;
        });
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(goal);

  // What the check above stands on: a type with members more under Goal_'s name (OdomGoal_'s)
  // is another type, which Cyclone refuses to match with the server's Goal_ writer.
  const ForeignType bigger(vorex_msgs_msg_dds__OdomGoal__desc, "vorex_msgs::msg::dds_::Goal_");
  dds::Participant other(domain_, Config());
  const dds_entity_t bigger_r = dds_create_reader(
      other.handle(), dds::MakeTopic(other.handle(), *bigger, dds::kGoalTopic), qos.get(), nullptr);
  ASSERT_GT(bigger_r, 0);
  std::optional<dds::IncompatibleQos> refused;
  while (!refused && std::chrono::steady_clock::now() < deadline) {
    refused = dds::TakeIncompatibleQos(bigger_r);
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->policy, "TYPE_CONSISTENCY_ENFORCEMENT");
  EXPECT_EQ(dds::MatchedCount(bigger_r, false), 0u);
}

TEST_F(DdsTransportTest, ARobotWithAStartPoseGetsNoAlignmentAndItsSessionGoesOn) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot);
  const SessionId session = WaitSession(name);
  hub_thread_.Post([&] { hub_.SendTo(session, Alignment(robot, true, 1)); });
  link->Send(GoalRequest(robot, 1.0));
  // The alignment is not sent, and leaves no gap in the messages' numbers: the Goal comes next,
  // as Goal_ (version 1's type).
  const std::optional<wire::ServerMessage> goal = link->Receive(kReceive);
  ASSERT_TRUE(goal && goal->has_goal()) << (goal ? goal->DebugString() : "none");
  EXPECT_EQ(goal->goal().frame(), wire::Goal::MAP);
  EXPECT_TRUE(Logged("a MapAlignment for a robot with a start pose not sent"));
}

TEST_F(DdsTransportTest, OrderHoldsUnderABurstOfObservationsThenARequest) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot);
  const SessionId session = WaitSession(name);
  constexpr int kRounds = 3;
  constexpr int kBurst = 40;
  std::vector<wire::ClientMessage> sent;
  for (int round = 0; round < kRounds; ++round) {
    for (int i = 0; i < kBurst; ++i) {
      sent.push_back(Observation(robot, round * 10.0 + i * 0.125, round * 100 + i));
      link->Send(sent.back());
    }
    if (round > 0) {
      wire::ClientMessage outcome;
      outcome.mutable_goal_outcome()->set_robot_id(robot);
      outcome.mutable_goal_outcome()->set_status(wire::GoalOutcome::REACHED);
      outcome.mutable_goal_outcome()->set_stamp_s(round * 10.0 + 5.0);
      sent.push_back(outcome);
      link->Send(outcome);
    }
    sent.push_back(GoalRequest(robot, round * 10.0 + 6.0));
    link->Send(sent.back());
    std::optional<wire::ServerMessage> goal = link->Receive(kReceive);
    ASSERT_TRUE(goal && goal->has_goal());
    EXPECT_EQ(goal->goal().step(), static_cast<uint32_t>(round + 1));
  }
  ASSERT_TRUE(hub_.WaitFor([&](const std::vector<Event>& e) {
    return ReceivedBy(e, session).size() == sent.size() + 1;
  }));
  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), session);
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_TRUE(MessageDifferencer::Equals(got[i + 1], sent[i]))
        << "message " << i << ": got " << got[i + 1].ShortDebugString().substr(0, 120);
  }
}

TEST_F(DdsTransportTest, ALinkWhoseParticipantIsDeletedIsClosed) {
  const std::string a = RobotName(0), b = RobotName(1);
  std::unique_ptr<RobotLink> first = Welcomed(a);
  std::unique_ptr<RobotLink> second = Welcomed(b);
  const SessionId sa = WaitSession(a), sb = WaitSession(b);
  // A robot that says Bye and leaves at once: the Bye still reaches the hub, before Closed.
  wire::ClientMessage bye;
  bye.mutable_bye()->set_reason("done");
  first->Send(bye);
  first->Close();  // deletes its participant
  EXPECT_TRUE(hub_.WaitFor([&](const std::vector<Event>& e) { return IsClosed(e, sa); }));
  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), sa);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_TRUE(MessageDifferencer::Equals(got[1], bye));
  EXPECT_TRUE(Logged("robot \"" + a + "\": its participant left the domain"));
  EXPECT_THROW(first->Send(GoalRequest(0, 1.0)), LinkError);
  second.reset();  // the destructor deletes it too
  EXPECT_TRUE(hub_.WaitFor([&](const std::vector<Event>& e) { return IsClosed(e, sb); }));
}

TEST_F(DdsTransportTest, BadSamplesReachTheHubAsTheMessagesTheySay) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> link = Welcomed(name, &robot);
  const SessionId session = WaitSession(name);
  wire::ClientMessage nan_pose = Observation(robot, 1.0, 3);
  nan_pose.mutable_observation()->mutable_pose()->set_x(std::nan(""));
  wire::ClientMessage short_scan = Observation(robot, 2.0, 4);
  short_scan.mutable_observation()->mutable_scan()->mutable_ranges()->RemoveLast();
  wire::ClientMessage bad_outcome;
  bad_outcome.mutable_goal_outcome()->set_robot_id(robot + 5);
  bad_outcome.mutable_goal_outcome()->set_stamp_s(std::nan(""));
  link->Send(nan_pose);
  link->Send(short_scan);
  link->Send(bad_outcome);
  ASSERT_TRUE(hub_.WaitFor(
      [&](const std::vector<Event>& e) { return ReceivedBy(e, session).size() == 4; }));
  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), session);
  EXPECT_TRUE(std::isnan(got[1].observation().pose().x()));
  EXPECT_EQ(got[2].observation().scan().ranges_size(), 719);
  EXPECT_EQ(got[3].goal_outcome().robot_id(), robot + 5);
  EXPECT_TRUE(std::isnan(got[3].goal_outcome().stamp_s()));
  EXPECT_EQ(got[3].goal_outcome().status(), wire::GoalOutcome::STATUS_UNSPECIFIED);
}

TEST_F(DdsTransportTest, AMessageBeforeHelloIsAnsweredByTheHub) {
  std::unique_ptr<RobotLink> link = Link();
  link->Send(GoalRequest(0, 1.0));
  std::optional<wire::ServerMessage> error = link->Receive(kReceive);
  ASSERT_TRUE(error.has_value());
  ASSERT_TRUE(error->has_error()) << error->DebugString();
  EXPECT_EQ(error->error().code(), wire::Error::NOT_REGISTERED);
  // The hub closed the session after its Error: the link is done.
  EXPECT_THROW(link->Receive(100ms), LinkError);
}

TEST_F(DdsTransportTest, AHelloForANameInUseIsRefusedAndTheFirstRobotKeepsItsSession) {
  const std::string name = RobotName(0);
  uint32_t robot = 0;
  std::unique_ptr<RobotLink> first = Welcomed(name, &robot);
  std::unique_ptr<RobotLink> imposter = Link();
  imposter->Send(Hello(name));
  std::optional<wire::ServerMessage> error = imposter->Receive(kReceive);
  ASSERT_TRUE(error && error->has_error());
  EXPECT_EQ(error->error().code(), wire::Error::ALREADY_REGISTERED);
  // The first robot heard nothing of it and is still served.
  first->Send(Observation(robot, 1.0, 5));
  first->Send(GoalRequest(robot, 1.0));
  std::optional<wire::ServerMessage> goal = first->Receive(kReceive);
  ASSERT_TRUE(goal.has_value());
  EXPECT_TRUE(goal->has_goal()) << goal->DebugString();
}

TEST_F(DdsTransportTest, TheLinkFailsWhenTheServerIsGone) {
  std::unique_ptr<RobotLink> link = Welcomed(RobotName(0));
  transport_.reset();
  EXPECT_THROW(link->Receive(kReceive), LinkError);
}

// What a ROS 2 node with the vorex_msgs package does: plain DDS samples on the documented
// topics, no message numbers (seq 0, observations_before 0), no await_discovery.
void DdsTransportTest::ServeAPlainRos2Robot(bool sensor_data_scan) {
  if (sensor_data_scan) {  // a transport whose scan readers match best-effort publishers
    transport_.reset();
    DdsTransportOptions options;
    options.cyclone_config = Config();
    options.reliable_scans = false;
    transport_ = std::make_unique<DdsTransport>(
        hub_, domain_, options,
        [this](std::function<void()> f) { hub_thread_.Post(std::move(f)); });
  }
  const std::string name = RobotName(0);
  dds::Participant ros(domain_, Config());
  const dds_entity_t p = ros.handle();
  const dds::QosPtr qos = dds::SessionQos();
  // rclcpp::SensorDataQoS: best effort, volatile, keep last 5.
  dds::QosPtr sensor_qos(dds_create_qos());
  dds_qset_reliability(sensor_qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(sensor_qos.get(), DDS_HISTORY_KEEP_LAST, 5);
  auto writer = [&](const dds_topic_descriptor_t& d, const std::string& topic) {
    return dds_create_writer(p, dds::MakeTopic(p, d, topic), qos.get(), nullptr);
  };
  auto reader = [&](const dds_topic_descriptor_t& d, const std::string& topic) {
    return dds_create_reader(p, dds::MakeTopic(p, d, topic), qos.get(), nullptr);
  };
  const dds_entity_t hello_w = writer(vorex_msgs_msg_dds__Hello__desc, dds::kHelloTopic);
  const dds_entity_t request_w =
      writer(vorex_msgs_msg_dds__GoalRequest__desc, dds::kGoalRequestTopic);
  const dds_entity_t scan_w = dds_create_writer(
      p, dds::MakeTopic(p, sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic(name)),
      sensor_data_scan ? sensor_qos.get() : qos.get(), nullptr);
  const dds_entity_t pose_w =
      writer(geometry_msgs_msg_dds__PoseStamped__desc, dds::PoseTopic(name));
  const dds_entity_t welcome_r = reader(vorex_msgs_msg_dds__Welcome__desc, dds::kWelcomeTopic);
  const dds_entity_t goal_r = reader(vorex_msgs_msg_dds__Goal__desc, dds::kGoalTopic);
  ASSERT_TRUE(WaitMatched(hello_w, true) && WaitMatched(welcome_r, false));

  const wire::ClientMessage hello = Hello(name);
  const dds::Sample<dds::HelloMsg> hello_sample = dds::ToDds(hello.hello(), 0, false);
  ASSERT_EQ(dds_write(hello_w, &hello_sample.msg), DDS_RETCODE_OK);
  const std::optional<wire::ServerMessage> welcome =
      TakeAddressed<dds::WelcomeMsg>(welcome_r, name, ros.guid());
  ASSERT_TRUE(welcome && welcome->has_welcome());
  const uint32_t robot = welcome->welcome().robot_id();
  const SessionId session = WaitSession(name);

  ASSERT_TRUE(WaitMatched(scan_w, true) && WaitMatched(pose_w, true));
  const wire::ClientMessage observation = Observation(robot, 4.5, 9);
  const dds::ObservationSamples samples = dds::ToDds(observation.observation(), name);
  ASSERT_EQ(dds_write(scan_w, &samples.scan.msg), DDS_RETCODE_OK);
  ASSERT_EQ(dds_write(pose_w, &samples.pose.msg), DDS_RETCODE_OK);
  // Unnumbered messages are handed on as they come: wait for the observation before asking.
  ASSERT_TRUE(hub_.WaitFor(
      [&](const std::vector<Event>& e) { return ReceivedBy(e, session).size() == 2; }));
  const wire::ClientMessage request = GoalRequest(robot, 5.0);
  const dds::Sample<dds::GoalRequestMsg> request_sample =
      dds::ToDds(request.goal_request(), name, {});
  ASSERT_EQ(dds_write(request_w, &request_sample.msg), DDS_RETCODE_OK);
  const std::optional<wire::ServerMessage> goal =
      TakeAddressed<dds::GoalMsg>(goal_r, name, ros.guid());
  ASSERT_TRUE(goal && goal->has_goal());
  EXPECT_EQ(goal->goal().robot_id(), robot);

  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), session);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_TRUE(MessageDifferencer::Equals(got[0], hello));
  EXPECT_TRUE(MessageDifferencer::Equals(got[1], observation));
  EXPECT_TRUE(MessageDifferencer::Equals(got[2], request));
}

TEST_F(DdsTransportTest, APlainRos2RobotWithoutMessageNumbersIsServed) {
  ServeAPlainRos2Robot(false);
}

TEST_F(DdsTransportTest, AScanPublishedWithSensorDataQosIsReadWithBestEffortScans) {
  ServeAPlainRos2Robot(true);
}

// A ROS 2 node written from the vorex_msgs package alone: its readers and writers of the
// vorex topics a robot uses (none on rt/vorex/episode_report, which is for simulators), its
// scan (reliable, or best effort as rclcpp::SensorDataQoS) and pose writers.
struct Ros2Robot {
  Ros2Robot(uint32_t domain, std::string robot, bool best_effort_scan)
      : participant(domain, Config()), name(std::move(robot)) {
    const dds_entity_t p = participant.handle();
    const dds::QosPtr qos = dds::SessionQos();
    dds::QosPtr sensor_qos(dds_create_qos());
    dds_qset_reliability(sensor_qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(sensor_qos.get(), DDS_HISTORY_KEEP_LAST, 5);
    auto writer = [&](const dds_topic_descriptor_t& d, const std::string& topic,
                      const dds_qos_t* q) {
      return dds_create_writer(p, dds::MakeTopic(p, d, topic), q, nullptr);
    };
    auto reader = [&](const dds_topic_descriptor_t& d, const std::string& topic) {
      return dds_create_reader(p, dds::MakeTopic(p, d, topic), qos.get(), nullptr);
    };
    hello_w = writer(vorex_msgs_msg_dds__Hello__desc, dds::kHelloTopic, qos.get());
    request_w = writer(vorex_msgs_msg_dds__GoalRequest__desc, dds::kGoalRequestTopic, qos.get());
    outcome_w = writer(vorex_msgs_msg_dds__GoalOutcome__desc, dds::kGoalOutcomeTopic, qos.get());
    bye_w = writer(vorex_msgs_msg_dds__Bye__desc, dds::kByeTopic, qos.get());
    scan_w = writer(sensor_msgs_msg_dds__LaserScan__desc, dds::ScanTopic(name),
                    best_effort_scan ? sensor_qos.get() : qos.get());
    pose_w = writer(geometry_msgs_msg_dds__PoseStamped__desc, dds::PoseTopic(name), qos.get());
    welcome_r = reader(vorex_msgs_msg_dds__Welcome__desc, dds::kWelcomeTopic);
    goal_r = reader(vorex_msgs_msg_dds__Goal__desc, dds::kGoalTopic);
    error_r = reader(vorex_msgs_msg_dds__Error__desc, dds::kErrorTopic);
    server_bye_r = reader(vorex_msgs_msg_dds__ServerBye__desc, dds::kServerByeTopic);
  }

  // Whether the robot's vorex endpoints have all matched the server's (from the robot's side).
  bool WaitForTheServer() const {
    for (dds_entity_t w : {hello_w, request_w, outcome_w, bye_w}) {
      if (!WaitMatched(w, true)) return false;
    }
    for (dds_entity_t r : {welcome_r, goal_r, error_r, server_bye_r}) {
      if (!WaitMatched(r, false)) return false;
    }
    return true;
  }

  void SendHello(bool await_discovery) const {
    const dds::Sample<dds::HelloMsg> hello = dds::ToDds(Hello(name).hello(), 0, await_discovery);
    ASSERT_EQ(dds_write(hello_w, &hello.msg), DDS_RETCODE_OK);
  }

  // An observation and the goal request after it, unnumbered, written back to back.
  void SendObservationAndRequest(const wire::ClientMessage& observation,
                                 const wire::ClientMessage& request) const {
    const dds::ObservationSamples samples = dds::ToDds(observation.observation(), name);
    ASSERT_EQ(dds_write(scan_w, &samples.scan.msg), DDS_RETCODE_OK);
    ASSERT_EQ(dds_write(pose_w, &samples.pose.msg), DDS_RETCODE_OK);
    const dds::Sample<dds::GoalRequestMsg> r = dds::ToDds(request.goal_request(), name, {});
    ASSERT_EQ(dds_write(request_w, &r.msg), DDS_RETCODE_OK);
  }

  dds::Participant participant;
  std::string name;
  dds_entity_t hello_w = 0, request_w = 0, outcome_w = 0, bye_w = 0, scan_w = 0, pose_w = 0;
  dds_entity_t welcome_r = 0, goal_r = 0, error_r = 0, server_bye_r = 0;
};

TEST_F(DdsTransportTest, ARos2RobotWithoutAnEpisodeReportWriterIsWelcomedWithoutWaiting) {
  // A discovery timeout far beyond the test's wait: the Welcome must not wait for it.
  transport_.reset();
  DdsTransportOptions options;
  options.cyclone_config = Config();
  options.peers_are_loopback = true;
  options.discovery_timeout = std::chrono::minutes(10);
  transport_ = std::make_unique<DdsTransport>(
      hub_, domain_, options, [this](std::function<void()> f) { hub_thread_.Post(std::move(f)); });
  Ros2Robot robot(domain_, RobotName(0), false);
  ASSERT_TRUE(robot.WaitForTheServer());
  robot.SendHello(/*await_discovery=*/true);
  const std::optional<wire::ServerMessage> welcome =
      TakeAddressed<dds::WelcomeMsg>(robot.welcome_r, robot.name, robot.participant.guid());
  ASSERT_TRUE(welcome && welcome->has_welcome());
}

TEST_F(DdsTransportTest, AnUnnumberedRequestNeverOvertakesTheObservationBeforeIt) {
  // A one-robot fleet without message numbers, round after round: observation, then at once
  // the request. The hub must see each observation before the request that follows it.
  constexpr int kRounds = 25;
  Ros2Robot robot(domain_, RobotName(0), false);
  ASSERT_TRUE(robot.WaitForTheServer());
  robot.SendHello(false);
  const std::optional<wire::ServerMessage> welcome =
      TakeAddressed<dds::WelcomeMsg>(robot.welcome_r, robot.name, robot.participant.guid());
  ASSERT_TRUE(welcome && welcome->has_welcome());
  const uint32_t id = welcome->welcome().robot_id();
  const SessionId session = WaitSession(robot.name);
  ASSERT_TRUE(WaitMatched(robot.scan_w, true) && WaitMatched(robot.pose_w, true));
  for (int round = 0; round < kRounds; ++round) {
    robot.SendObservationAndRequest(Observation(id, round + 0.5, round),
                                    GoalRequest(id, round + 0.75));
    const std::optional<wire::ServerMessage> goal =
        TakeAddressed<dds::GoalMsg>(robot.goal_r, robot.name, robot.participant.guid());
    ASSERT_TRUE(goal && goal->has_goal()) << "round " << round;
  }
  const std::vector<wire::ClientMessage> got = ReceivedBy(hub_.Events(), session);
  ASSERT_EQ(got.size(), 1u + 2 * kRounds);
  for (int round = 0; round < kRounds; ++round) {
    EXPECT_TRUE(got[1 + 2 * round].has_observation()) << "round " << round;
    EXPECT_TRUE(got[2 + 2 * round].has_goal_request()) << "round " << round;
  }
}

TEST_F(DdsTransportTest, ABestEffortScanAgainstReliableScanReadersIsLoggedAndRefused) {
  Ros2Robot robot(domain_, RobotName(0), /*best_effort_scan=*/true);
  ASSERT_TRUE(robot.WaitForTheServer());
  robot.SendHello(false);
  const std::optional<wire::ServerMessage> error =
      TakeAddressed<dds::ErrorMsg>(robot.error_r, robot.name, robot.participant.guid());
  ASSERT_TRUE(error && error->has_error()) << (error ? error->DebugString() : "none");
  EXPECT_EQ(error->error().code(), wire::Error::BAD_VALUE);
  const std::string& text = error->error().message();
  EXPECT_NE(text.find(dds::ScanTopic(robot.name)), std::string::npos) << text;
  EXPECT_NE(text.find("RELIABILITY"), std::string::npos) << text;
  EXPECT_NE(text.find("--dds-best-effort-scans"), std::string::npos) << text;
  EXPECT_TRUE(Logged("robot \"" + robot.name + "\": " + dds::ScanTopic(robot.name) +
                     ": a writer's QoS is incompatible with the server's reader (RELIABILITY"));
}

TEST_F(DdsTransportTest, SixteenLinksInOneProcessAllGetTheirWelcome) {
  std::vector<std::unique_ptr<RobotLink>> links;
  for (int i = 0; i < 16; ++i) {
    links.push_back(Link());
    links.back()->Send(Hello(RobotName(i)));
  }
  std::set<uint32_t> ids;
  for (auto& link : links) {
    std::optional<wire::ServerMessage> welcome = link->Receive(kReceive);
    ASSERT_TRUE(welcome && welcome->has_welcome());
    ids.insert(welcome->welcome().robot_id());
  }
  EXPECT_EQ(ids.size(), 16u);
}

constexpr int kProcessObservations = 5;  // what each robot process sends before its request

// Each robot of a real fleet is its own process, and each process on a domain takes a DDS
// participant index of its own: with Cyclone's default MaxAutoParticipantIndex (9) the 11th
// process could not join. 16 robot processes (this test is the 17th) all get their Welcome,
// and then a Goal for observations and a request sent at once after it (discovery between
// processes is not instantaneous: nothing may be lost to it). The robots' links are given no
// configuration: they use the built-in copy of deploy/cyclonedds-loopback.xml.
TEST_F(DdsTransportTest, SixteenRobotProcessesJoinTheDomain) {
  constexpr int kRobots = 16;
  std::vector<pid_t> children;
  for (int i = 0; i < kRobots; ++i) {
    const std::string filter = "--gtest_filter=DdsRobotProcess.SaysHelloAndWaitsForWelcome";
    const std::string robot_env = "VOREX_DDS_TEST_ROBOT=" + RobotName(i);
    const std::string domain_env = "VOREX_DDS_TEST_DOMAIN=" + std::to_string(domain_);
    std::vector<std::string> env_strings = {robot_env, domain_env};
    // Without CYCLONEDDS_URI the robots' links use the built-in loopback configuration.
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::string_view(*e).rfind("CYCLONEDDS_URI=", 0) != 0) env_strings.emplace_back(*e);
    }
    std::vector<char*> env;
    for (std::string& s : env_strings) env.push_back(s.data());
    env.push_back(nullptr);
    std::string self = "/proc/self/exe";
    std::vector<char*> argv = {self.data(), const_cast<char*>(filter.c_str()), nullptr};
    pid_t pid = 0;
    ASSERT_EQ(posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), env.data()), 0);
    children.push_back(pid);
  }
  int served = 0;
  for (pid_t pid : children) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) ++served;
  }
  EXPECT_EQ(served, kRobots);
  // Across processes too, each robot's observations came before its request.
  const std::vector<Event> events = hub_.Events();
  for (int i = 0; i < kRobots; ++i) {
    const std::optional<SessionId> session = SessionOf(events, RobotName(i));
    ASSERT_TRUE(session.has_value()) << RobotName(i);
    const std::vector<wire::ClientMessage> got = ReceivedBy(events, *session);
    ASSERT_EQ(got.size(), kProcessObservations + 2u) << RobotName(i);
    for (int k = 0; k < kProcessObservations; ++k) {
      EXPECT_TRUE(got[1 + k].has_observation()) << RobotName(i) << " message " << 1 + k;
    }
    EXPECT_TRUE(got.back().has_goal_request()) << RobotName(i);
  }
}

// The robot process of the test above; skipped when run on its own.
TEST(DdsRobotProcess, SaysHelloAndWaitsForWelcome) {
  const char* robot = std::getenv("VOREX_DDS_TEST_ROBOT");
  const char* domain = std::getenv("VOREX_DDS_TEST_DOMAIN");
  if (robot == nullptr || domain == nullptr)
    GTEST_SKIP() << "run by SixteenRobotProcessesJoinTheDomain";
  DdsLinkOptions options;  // no configuration: the built-in one (the same file's content)
  options.discovery_timeout = 60s;
  std::unique_ptr<RobotLink> link = MakeDdsLink(static_cast<uint32_t>(std::atoi(domain)), options);
  link->Send(Hello(robot));
  std::optional<wire::ServerMessage> welcome = link->Receive(60s);
  ASSERT_TRUE(welcome.has_value());
  ASSERT_TRUE(welcome->has_welcome());
  const uint32_t id = welcome->welcome().robot_id();
  for (int i = 0; i < kProcessObservations; ++i) link->Send(Observation(id, i * 0.25, i));
  link->Send(GoalRequest(id, 2.0));
  std::optional<wire::ServerMessage> goal = link->Receive(60s);
  ASSERT_TRUE(goal.has_value());
  ASSERT_TRUE(goal->has_goal()) << goal->DebugString();
}

}  // namespace
}  // namespace vorex
