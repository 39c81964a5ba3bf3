#include "server/decision_hub.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>

#include "proto/framing.h"

namespace vorex {
namespace {

using wire::Error;

// A session whose messages the test reads.
class FakeSink final : public SessionSink {
 public:
  explicit FakeSink(bool loopback = true) : loopback_(loopback) {}
  void Send(const wire::ServerMessage& message) override { sent.push_back(message); }
  void Close() override { closed = true; }
  bool IsLoopback() const override { return loopback_; }
  std::string Describe() const override { return "fake"; }

  wire::ServerMessage Take() {
    EXPECT_FALSE(sent.empty());
    if (sent.empty()) return {};
    wire::ServerMessage m = sent.front();
    sent.pop_front();
    return m;
  }
  std::deque<wire::ServerMessage> sent;
  bool closed = false;

 private:
  bool loopback_;
};

LaserScan ScanWithWallAt(const RobotSpec& spec, float range) {
  LaserScan scan;
  scan.angle_min = spec.lidar.angle_min;
  scan.angle_increment = spec.lidar.angle_increment();
  scan.range_min = spec.lidar.range_min;
  scan.range_max = spec.lidar.range_max;
  scan.ranges.assign(static_cast<size_t>(spec.lidar.beams), range);
  return scan;
}

wire::ClientMessage Hello(const std::string& name, uint32_t fleet_size = 0,
                          const std::string& token = "") {
  wire::HelloInfo h;
  h.robot_name = name;
  h.fleet_token = token;
  h.fleet_size = fleet_size;
  h.start_pose = {0.0, 0.0, 0.0};
  h.map_hint = GridGeometry(0.1, {-8.0, -8.0}, {160, 160});
  wire::ClientMessage m;
  *m.mutable_hello() = wire::ToWire(h);
  return m;
}

wire::ClientMessage Observation(int robot, double stamp, Pose2 pose, float wall) {
  wire::ClientMessage m;
  *m.mutable_observation() =
      wire::ToWire(wire::ObservationInfo{robot, stamp, pose, ScanWithWallAt(RobotSpec(), wall)});
  return m;
}

wire::ClientMessage Request(int robot, double stamp) {
  wire::ClientMessage m;
  *m.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{robot, stamp});
  return m;
}

struct Clock {
  std::chrono::steady_clock::time_point now{};
  DecisionHub::Clock fn() {
    return [this] { return now; };
  }
};

HubConfig Config() {
  HubConfig c;
  c.strategy = "nearest";
  return c;
}

TEST(DecisionHubTest, ASyncRoundWaitsForEveryRobotAndAnswersEach) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto a = std::make_shared<FakeSink>();
  auto b = std::make_shared<FakeSink>();
  const SessionId sa = hub.Open(a);
  const SessionId sb = hub.Open(b);
  hub.Receive(sa, Hello("a", 2));
  hub.Receive(sb, Hello("b", 2));
  ASSERT_TRUE(a->Take().has_welcome());
  ASSERT_TRUE(b->Take().has_welcome());
  hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  hub.Receive(sb, Observation(1, 0.0, {1.0, 0.0, 0.0}, 3.0f));
  hub.Receive(sa, Request(0, 0.0));
  EXPECT_TRUE(a->sent.empty()) << "the round waits for b";
  hub.Receive(sb, Request(1, 0.0));
  const wire::ServerMessage ga = a->Take();
  const wire::ServerMessage gb = b->Take();
  ASSERT_TRUE(ga.has_goal());
  ASSERT_TRUE(gb.has_goal());
  EXPECT_EQ(ga.goal().step(), 1u);
  EXPECT_EQ(gb.goal().robot_id(), 1u);
  EXPECT_GE(ga.goal().cell_size(), 3) << "the robot's Voronoi cell";
}

// The sync round applies what arrived in the runner's order, whatever order it arrived in.
TEST(DecisionHubTest, ASyncRoundIsIndependentOfTheDeliveryOrder) {
  auto run = [](bool b_first) {
    DecisionHub hub(Config(), nullptr, std::nullopt);
    auto a = std::make_shared<FakeSink>();
    auto b = std::make_shared<FakeSink>();
    const SessionId sa = hub.Open(a);
    const SessionId sb = hub.Open(b);
    hub.Receive(sa, Hello("a", 2));
    hub.Receive(sb, Hello("b", 2));
    std::vector<std::pair<SessionId, wire::ClientMessage>> as, bs;
    for (int k = 0; k < 4; ++k) {
      as.push_back({sa, Observation(0, 0.2 * k, {0.5 * k, 0.0, 0.0}, 2.0f + 0.3f * k)});
      bs.push_back({sb, Observation(1, 0.2 * k, {0.0, 0.5 * k, 1.0}, 4.0f - 0.4f * k)});
    }
    as.push_back({sa, Request(0, 1.0)});
    bs.push_back({sb, Request(1, 1.0)});
    const auto& first = b_first ? bs : as;
    const auto& second = b_first ? as : bs;
    for (const auto& [s, m] : first) hub.Receive(s, m);
    for (const auto& [s, m] : second) hub.Receive(s, m);
    a->Take();
    b->Take();
    return std::make_pair(a->Take().goal().SerializeAsString(), b->Take().goal().SerializeAsString());
  };
  EXPECT_EQ(run(false), run(true));
}

TEST(DecisionHubTest, TheTokenIsRequiredFromEveryoneWhenSet) {
  HubConfig c = Config();
  c.fleet_token = "s3cret";
  DecisionHub hub(c, nullptr, std::nullopt);
  auto wrong = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(wrong), Hello("x", 0, "guess"));
  EXPECT_EQ(wrong->Take().error().code(), Error::BAD_TOKEN);
  EXPECT_TRUE(wrong->closed);
  auto right = std::make_shared<FakeSink>(/*loopback=*/false);
  hub.Receive(hub.Open(right), Hello("y", 0, "s3cret"));
  EXPECT_TRUE(right->Take().has_welcome());
}

TEST(DecisionHubTest, WithoutATokenOnlyLoopbackPeersAreAdmitted) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto remote = std::make_shared<FakeSink>(/*loopback=*/false);
  hub.Receive(hub.Open(remote), Hello("remote"));
  EXPECT_EQ(remote->Take().error().code(), Error::BAD_TOKEN);
  auto local = std::make_shared<FakeSink>(/*loopback=*/true);
  hub.Receive(hub.Open(local), Hello("local"));
  EXPECT_TRUE(local->Take().has_welcome());
}

TEST(DecisionHubTest, ConstantTimeEqualsComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abd"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abcd"));
  EXPECT_FALSE(ConstantTimeEquals("", "a"));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
}

TEST(DecisionHubTest, AFullFleetRefusesTheNextRobot) {
  HubConfig c = Config();
  c.max_robots = 1;
  DecisionHub hub(c, nullptr, std::nullopt);
  auto a = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(a), Hello("a"));
  auto b = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(b), Hello("b"));
  EXPECT_EQ(b->Take().error().code(), Error::FLEET_FULL);
  EXPECT_TRUE(b->closed);
}

TEST(DecisionHubTest, RequestsOverTheRateAreDroppedButTheSessionStays) {
  HubConfig c = Config();
  c.schedule = HubSchedule::kAsync;
  c.max_goal_requests_per_s = 1.0;
  c.goal_request_burst = 1.0;
  Clock clock;
  DecisionHub hub(c, nullptr, std::nullopt, clock.fn());
  auto a = std::make_shared<FakeSink>();
  const SessionId s = hub.Open(a);
  hub.Receive(s, Hello("a"));
  a->Take();
  hub.Receive(s, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  hub.Receive(s, Request(0, 0.0));
  EXPECT_TRUE(a->Take().has_goal());
  hub.Receive(s, Request(0, 0.1));  // no time has passed: over the rate
  const wire::ServerMessage limited = a->Take();
  ASSERT_TRUE(limited.has_error());
  EXPECT_EQ(limited.error().code(), Error::RATE_LIMITED);
  EXPECT_FALSE(a->closed);
  clock.now += std::chrono::seconds(2);
  hub.Receive(s, Request(0, 2.0));
  EXPECT_TRUE(a->Take().has_goal());
}

TEST(DecisionHubTest, SilenceDropsARobotAndReleasesTheRound) {
  HubConfig c = Config();
  c.silence_timeout_s = 5.0;
  Clock clock;
  DecisionHub hub(c, nullptr, std::nullopt, clock.fn());
  auto a = std::make_shared<FakeSink>();
  auto b = std::make_shared<FakeSink>();
  const SessionId sa = hub.Open(a);
  const SessionId sb = hub.Open(b);
  hub.Receive(sa, Hello("a", 2));
  hub.Receive(sb, Hello("b", 2));
  a->Take();
  b->Take();
  hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  hub.Receive(sa, Request(0, 0.0));
  clock.now += std::chrono::seconds(6);
  hub.CheckTimeouts();
  EXPECT_EQ(b->Take().error().code(), Error::TIMEOUT);
  EXPECT_TRUE(b->closed);
  EXPECT_TRUE(a->Take().has_goal()) << "the round went on without b";
  EXPECT_FALSE(a->closed) << "a was waiting for its goal, not silent";
  EXPECT_EQ(hub.robot_count(), 1);
}

TEST(DecisionHubTest, ANewSessionHasToSayHelloInTime) {
  HubConfig c = Config();
  c.hello_timeout_s = 1.0;
  Clock clock;
  DecisionHub hub(c, nullptr, std::nullopt, clock.fn());
  auto a = std::make_shared<FakeSink>();
  hub.Open(a);
  hub.CheckTimeouts();
  EXPECT_TRUE(a->sent.empty());
  clock.now += std::chrono::seconds(2);
  hub.CheckTimeouts();
  EXPECT_EQ(a->Take().error().code(), Error::TIMEOUT);
}

TEST(DecisionHubTest, TheEpisodeEndsWhenTheLastRobotLeavesAndTheNextFleetStartsAnother) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto a = std::make_shared<FakeSink>();
  const SessionId sa = hub.Open(a);
  hub.Receive(sa, Hello("a"));
  EXPECT_EQ(hub.episode_count(), 1);
  hub.Closed(sa);
  EXPECT_EQ(hub.robot_count(), 0);
  auto b = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(b), Hello("a"));  // the name is free again
  EXPECT_TRUE(b->Take().has_welcome());
  EXPECT_EQ(hub.episode_count(), 2);
}

TEST(DecisionHubTest, ShutdownSaysByeAndRefusesNewSessions) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto a = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(a), Hello("a"));
  a->Take();
  hub.Shutdown("maintenance");
  EXPECT_TRUE(a->Take().has_bye());
  EXPECT_TRUE(a->closed);
  auto late = std::make_shared<FakeSink>();
  hub.Open(late);
  EXPECT_EQ(late->Take().error().code(), Error::SHUTTING_DOWN);
}

TEST(DecisionHubTest, AnUnknownStrategyFailsAtConstruction) {
  HubConfig c = Config();
  c.strategy = "teleport";
  EXPECT_THROW(DecisionHub(c, nullptr, std::nullopt), std::invalid_argument);
}

}  // namespace
}  // namespace vorex
