#include "server/decision_hub.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <random>
#include <sstream>

#include "proto/framing.h"

namespace vorex {
namespace {

using wire::Error;

// A session whose messages the test reads.
class FakeSink final : public SessionSink {
 public:
  explicit FakeSink(bool loopback = true, std::string peer = "fake")
      : loopback_(loopback), peer_(std::move(peer)) {}
  void Send(const wire::ServerMessage& message) override { sent.push_back(message); }
  void Close() override { closed = true; }
  bool IsLoopback() const override { return loopback_; }
  std::string Describe() const override { return peer_ + ":1"; }
  std::string PeerAddress() const override { return peer_; }
  std::optional<Certificate> PeerCertificate() const override { return certificate; }

  wire::ServerMessage Take() {
    EXPECT_FALSE(sent.empty());
    if (sent.empty()) return {};
    wire::ServerMessage m = sent.front();
    sent.pop_front();
    return m;
  }
  std::deque<wire::ServerMessage> sent;
  bool closed = false;
  std::optional<Certificate> certificate;  // a verified TLS client certificate, when set

 private:
  bool loopback_;
  std::string peer_;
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
  *m.mutable_observation() = wire::ToWire(
      wire::ObservationInfo{RobotId(robot), stamp, pose, ScanWithWallAt(RobotSpec(), wall)});
  return m;
}

wire::ClientMessage Request(int robot, double stamp) {
  wire::ClientMessage m;
  *m.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{RobotId(robot), stamp});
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
  // The strategy's own record: nearest decides in no cell, so none is sent.
  EXPECT_EQ(ga.goal().cell_size(), 0);
  EXPECT_EQ(ga.goal().cell_kind(), wire::Goal::CELL_KIND_NONE);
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
    return std::make_pair(a->Take().goal().SerializeAsString(),
                          b->Take().goal().SerializeAsString());
  };
  EXPECT_EQ(run(false), run(true));
}

// After the first round an observation is applied once every robot has handed on something
// stamped later (no robot can precede it any more), not only at the round; the round decides
// the same whether its observations came interleaved or one robot's after the other's (a's
// waiting for b's). A stamp that goes back is applied as it arrives.
TEST(DecisionHubTest, ObservationsAreAppliedOnceNoRobotCanPrecedeThem) {
  auto run = [](bool interleaved, std::vector<size_t>* queued) {
    DecisionHub hub(Config(), nullptr, std::nullopt);
    auto a = std::make_shared<FakeSink>();
    auto b = std::make_shared<FakeSink>();
    const SessionId sa = hub.Open(a);
    const SessionId sb = hub.Open(b);
    hub.Receive(sa, Hello("a", 2));
    hub.Receive(sb, Hello("b", 2));
    hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}, 2.0f));
    hub.Receive(sb, Observation(1, 0.0, {1.0, 0.0, 0.0}, 2.0f));
    hub.Receive(sa, Request(0, 0.0));
    hub.Receive(sb, Request(1, 0.0));  // round 1
    std::vector<std::pair<SessionId, wire::ClientMessage>> as, bs, order;
    for (int k = 1; k <= 4; ++k) {
      as.push_back({sa, Observation(0, 1.0 * k, {0.5 * k, 0.0, 0.0}, 2.0f + 0.3f * k)});
      bs.push_back({sb, Observation(1, 1.0 * k, {0.0, 0.5 * k, 1.0}, 4.0f - 0.4f * k)});
    }
    for (size_t k = 0; k < as.size(); ++k) {
      if (interleaved) {
        order.push_back(as[k]);
        order.push_back(bs[k]);
      }
    }
    if (!interleaved) {
      order = as;
      order.insert(order.end(), bs.begin(), bs.end());
    }
    for (const auto& [s, m] : order) {
      hub.Receive(s, m);
      if (queued) queued->push_back(hub.queued_bytes());
    }
    if (interleaved) {
      // a's observation stamped 0.5, older than the 3.0 applied already: applied at once.
      const size_t before = hub.queued_bytes();
      hub.Receive(sa, Observation(0, 0.5, {0.2, 0.0, 0.0}, 3.0f));
      EXPECT_EQ(hub.queued_bytes(), before);
    } else {
      hub.Receive(sa, Observation(0, 0.5, {0.2, 0.0, 0.0}, 3.0f));
    }
    hub.Receive(sa, Request(0, 5.0));
    hub.Receive(sb, Request(1, 5.0));  // round 2
    EXPECT_EQ(hub.queued_bytes(), 0u);
    a->Take();
    b->Take();
    return std::make_pair(a->Take().goal().SerializeAsString(),
                          b->Take().goal().SerializeAsString());
  };
  std::vector<size_t> queued;
  const auto interleaved = run(true, &queued);
  // a@1 waits for b to hand on something later than 1 (b@2), then goes with b@1; and so on.
  ASSERT_EQ(queued.size(), 8u);
  const size_t scan = queued[0];
  EXPECT_GT(scan, 0u);
  const std::vector<size_t> expected = {1, 2, 3, 2, 3, 2, 3, 2};
  for (size_t k = 0; k < expected.size(); ++k) EXPECT_EQ(queued[k], expected[k] * scan) << k;
  // All of a's first: they wait until b@2 arrives.
  std::vector<size_t> piled;
  const auto one_after_the_other = run(false, &piled);
  EXPECT_EQ(piled[4], 5 * scan);
  EXPECT_EQ(interleaved, one_after_the_other);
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

// ---------------------------------------------------------------------------------------
// Storage failures (issue 9, item 1): a real RunStore whose connection fails on command.

class TempDb {
 public:
  TempDb() {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() /
           ("vorex-hub-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
  }
  ~TempDb() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  std::filesystem::path file() const { return dir_ / "hub.db"; }

 private:
  std::filesystem::path dir_;
};

using Fault = RunStore::StorageFault;

struct StoredHub {
  TempDb dir;
  RunStore store{dir.file(), RunStoreOptions{.busy_timeout_ms = 20}};
  RunId run = store.CreateRun({"nearest", "test", "{}", ""});
  Clock clock;
  DecisionHub hub;
  explicit StoredHub(HubConfig c = Config()) : hub(c, &store, run, clock.fn()) {}

  EpisodeId Episode() { return store.GetRun(run)->episodes.at(0).id; }
  size_t Decisions() { return store.ListDecisions(Episode()).size(); }
};

TEST(DecisionHubTest, ARoundPastItsBudgetSendsAndStoresOutOfTimeAndCountsIt) {
  HubConfig config = Config();
  config.decision_budget = std::chrono::nanoseconds(1);  // spent before the strategy looks
  StoredHub h(config);
  auto a = std::make_shared<FakeSink>();
  const SessionId s = h.hub.Open(a);
  h.hub.Receive(s, Hello("a", 1));
  ASSERT_TRUE(a->Take().has_welcome());
  h.hub.Receive(s, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  h.hub.Receive(s, Request(0, 0.0));
  const wire::ServerMessage goal = a->Take();
  ASSERT_TRUE(goal.has_goal());
  EXPECT_FALSE(goal.goal().has_target());
  EXPECT_EQ(goal.goal().no_target_reason(), wire::Goal::OUT_OF_TIME);
  EXPECT_EQ(h.hub.out_of_time_decisions(), 1);
  const std::vector<StoredDecision> stored = h.store.ListDecisions(h.Episode());
  ASSERT_EQ(stored.size(), 1u);
  EXPECT_EQ(stored[0].no_target, NoTargetReason::kOutOfTime);
  EXPECT_TRUE(stored[0].out_of_time);
  EXPECT_EQ(stored[0].cell_kind, CellKind::kNone);
}

// A daemon that dies (the hub destroyed without Shutdown) leaves its open episode with a
// checkpoint; a new hub resumes it: the robots reconnect at their places, a robot asking again
// for the goal it was decided (same stamp) gets that goal, stored once, and the next round
// goes on from the saved state, its map included.
TEST(DecisionHubTest, AResumedEpisodeTakesItsRobotsBackAndSendsAnUndeliveredGoalAgain) {
  TempDb dir;
  RunStore store(dir.file());
  const RunId run = store.CreateRun({"nearest", "test", "{}", ""});
  Clock clock;
  wire::Goal first_a, first_b;
  int64_t known_before = 0;
  {
    DecisionHub hub(Config(), &store, run, clock.fn());
    auto a = std::make_shared<FakeSink>();
    auto b = std::make_shared<FakeSink>();
    const SessionId sa = hub.Open(a);
    const SessionId sb = hub.Open(b);
    hub.Receive(sa, Hello("a", 2));
    hub.Receive(sb, Hello("b", 2));
    ASSERT_TRUE(a->Take().has_welcome());
    ASSERT_TRUE(b->Take().has_welcome());
    hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}, 100.0f));
    hub.Receive(sb, Observation(1, 0.0, {1.0, 0.0, 0.0}, 100.0f));
    hub.Receive(sa, Request(0, 0.5));
    hub.Receive(sb, Request(1, 0.5));
    first_a = a->Take().goal();
    first_b = b->Take().goal();
    ASSERT_TRUE(first_a.has_target());
    const EpisodeId episode = store.GetRun(run)->episodes.at(0).id;
    ASSERT_EQ(store.ListDecisions(episode).size(), 2u);
    known_before = store.database().QueryInt("SELECT map_round FROM episode_checkpoints");
    EXPECT_EQ(known_before, 1) << "the map is saved with the round";
  }  // the daemon dies: no Shutdown, nothing stored as ended
  const std::optional<ResumableEpisode> resumable = store.FindResumableEpisode();
  ASSERT_TRUE(resumable);
  EXPECT_EQ(resumable->checkpoint.round, 1);

  HubConfig other = Config();
  other.strategy = "cost";
  DecisionHub wrong(other, &store, run, clock.fn());
  EXPECT_THROW(wrong.Resume(*resumable, 30.0), std::invalid_argument)
      << "a checkpoint of another strategy";

  DecisionHub hub(Config(), &store, run, clock.fn());
  hub.Resume(*resumable, 30.0);
  EXPECT_EQ(hub.robot_count(), 2);
  auto a = std::make_shared<FakeSink>();
  const SessionId sa = hub.Open(a);
  hub.Receive(sa, Hello("a", 2));
  const wire::ServerMessage welcome = a->Take();
  ASSERT_TRUE(welcome.has_welcome());
  EXPECT_EQ(welcome.welcome().robot_id(), 0u) << "its own place";
  EXPECT_EQ(welcome.welcome().episode_id(), static_cast<uint64_t>(resumable->episode.id.value));
  // It never got its goal: it asks again with the same stamp, and gets the same goal.
  hub.Receive(sa, Request(0, 0.5));
  const wire::ServerMessage again = a->Take();
  ASSERT_TRUE(again.has_goal());
  EXPECT_EQ(again.goal().SerializeAsString(), first_a.SerializeAsString());
  EXPECT_EQ(store.ListDecisions(resumable->episode.id).size(), 2u) << "stored once";

  // b comes back, both go on: round 2 is decided from the resumed state.
  auto b = std::make_shared<FakeSink>();
  const SessionId sb = hub.Open(b);
  hub.Receive(sb, Hello("b", 2));
  ASSERT_EQ(b->Take().welcome().robot_id(), 1u);
  wire::ClientMessage outcome;
  *outcome.mutable_goal_outcome() =
      wire::ToWire(wire::OutcomeInfo{RobotId(1), GoalStatus::kReached, 4.0});
  hub.Receive(sb, outcome);
  hub.Receive(sa, Observation(0, 5.0, {0.2, 0.0, 0.0}, 100.0f));
  hub.Receive(sb, Observation(1, 5.0, {1.2, 0.0, 0.0}, 100.0f));
  hub.Receive(sa, Request(0, 5.5));
  EXPECT_TRUE(a->sent.empty()) << "the round waits for b";
  hub.Receive(sb, Request(1, 5.5));
  const wire::ServerMessage second_a = a->Take();
  const wire::ServerMessage second_b = b->Take();
  ASSERT_TRUE(second_a.has_goal());
  EXPECT_EQ(second_a.goal().step(), 2u);
  EXPECT_EQ(second_b.goal().step(), 2u);
  const std::vector<StoredDecision> stored = store.ListDecisions(resumable->episode.id);
  ASSERT_EQ(stored.size(), 4u);
  EXPECT_EQ(stored[0].outcome, std::nullopt);
  EXPECT_EQ(stored[1].outcome, GoalStatus::kReached) << "b's outcome lands on its old decision";
  EXPECT_EQ(store.LoadEpisodeCheckpoint(resumable->episode.id)->round, 2);
}

TEST(DecisionHubTest, AResumedRobotNotBackWithinTheGraceIsDroppedAndTheEpisodeInterrupted) {
  TempDb dir;
  RunStore store(dir.file());
  const RunId run = store.CreateRun({"nearest", "test", "{}", ""});
  Clock clock;
  {
    DecisionHub hub(Config(), &store, run, clock.fn());
    auto a = std::make_shared<FakeSink>();
    const SessionId sa = hub.Open(a);
    hub.Receive(sa, Hello("a", 1));
    hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}, 100.0f));
    hub.Receive(sa, Request(0, 0.5));
  }
  const std::optional<ResumableEpisode> resumable = store.FindResumableEpisode();
  ASSERT_TRUE(resumable);
  DecisionHub hub(Config(), &store, run, clock.fn());
  hub.Resume(*resumable, 5.0);
  clock.now += std::chrono::seconds(4);
  hub.CheckTimeouts();
  EXPECT_EQ(hub.robot_count(), 1) << "still within the grace";
  clock.now += std::chrono::seconds(2);
  hub.CheckTimeouts();
  EXPECT_EQ(hub.robot_count(), 0);
  EXPECT_EQ(store.GetEpisode(resumable->episode.id)->status, EpisodeStatus::kInterrupted);
  EXPECT_FALSE(store.LoadEpisodeCheckpoint(resumable->episode.id));
}

TEST(DecisionHubTest, WithoutABudgetNothingRunsOutOfTime) {
  StoredHub h;
  auto a = std::make_shared<FakeSink>();
  const SessionId s = h.hub.Open(a);
  h.hub.Receive(s, Hello("a", 1));
  ASSERT_TRUE(a->Take().has_welcome());
  h.hub.Receive(s, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  h.hub.Receive(s, Request(0, 0.0));
  const wire::ServerMessage goal = a->Take();
  ASSERT_TRUE(goal.has_goal());
  EXPECT_NE(goal.goal().no_target_reason(), wire::Goal::OUT_OF_TIME);
  EXPECT_EQ(goal.goal().has_target(),
            goal.goal().no_target_reason() == wire::Goal::NO_TARGET_REASON_UNSPECIFIED);
  EXPECT_EQ(h.hub.out_of_time_decisions(), 0);
  EXPECT_FALSE(h.store.ListDecisions(h.Episode()).at(0).out_of_time);
}

class StorageFaultTest : public ::testing::TestWithParam<Fault> {};

// Read-only and locked refuse every write; a full disk refuses the write that needs a page.
TEST_P(StorageFaultTest, AGoalThatCannotBeStoredIsNotSentAndIsSentOnceStored) {
  StoredHub h;
  auto a = std::make_shared<FakeSink>();
  const SessionId s = h.hub.Open(a);
  h.hub.Receive(s, Hello("a", 1));
  ASSERT_TRUE(a->Take().has_welcome());
  h.store.InjectFaultForTesting(GetParam());
  int goals = 0;
  std::optional<wire::Error> refused;
  for (int k = 0; k < 400 && !refused; ++k) {
    h.clock.now += std::chrono::seconds(1);
    h.hub.Receive(s, Observation(0, k, {0.0, 0.0, 0.0}, 3.0f));
    h.hub.Receive(s, Request(0, k + 0.5));
    const wire::ServerMessage m = a->Take();
    if (m.has_error()) {
      refused = m.error();
    } else {
      ASSERT_TRUE(m.has_goal());
      ++goals;
      EXPECT_EQ(h.Decisions(), static_cast<size_t>(goals)) << "every goal sent is stored";
    }
  }
  ASSERT_TRUE(refused.has_value()) << "the fault never made a write fail";
  EXPECT_EQ(refused->code(), Error::STORAGE_UNAVAILABLE) << refused->message();
  EXPECT_NE(refused->message().find("again"), std::string::npos) << refused->message();
  EXPECT_FALSE(a->closed) << "the robot may ask again";
  EXPECT_EQ(h.Decisions(), static_cast<size_t>(goals)) << "the refused goal was not stored";
  // Still failing: refused again, nothing decided twice.
  h.hub.Receive(s, Request(0, 1000.0));
  EXPECT_EQ(a->Take().error().code(), Error::STORAGE_UNAVAILABLE);
  // Storage is back: the robot's next request gets the decision made for it, stored.
  h.store.InjectFaultForTesting(Fault::kNone);
  h.hub.Receive(s, Request(0, 1001.0));
  const wire::ServerMessage goal = a->Take();
  ASSERT_TRUE(goal.has_goal()) << goal.DebugString();
  EXPECT_EQ(goal.goal().step(), static_cast<uint32_t>(goals + 1));
  const std::vector<StoredDecision> stored = h.store.ListDecisions(h.Episode());
  ASSERT_EQ(stored.size(), static_cast<size_t>(goals + 1));
  EXPECT_EQ(stored.back().step, goals + 1);
  ASSERT_EQ(stored.back().target.has_value(), goal.goal().has_target());
  if (stored.back().target) {
    EXPECT_EQ(stored.back().target->x, goal.goal().target().x());
  }
  // And normal service after that.
  h.hub.Receive(s, Observation(0, 1002.0, {0.0, 0.0, 0.0}, 3.0f));
  h.hub.Receive(s, Request(0, 1002.5));
  EXPECT_TRUE(a->Take().has_goal());
  EXPECT_EQ(h.Decisions(), static_cast<size_t>(goals + 2));
  EXPECT_GE(h.hub.storage_failures(), 2);
}

INSTANTIATE_TEST_SUITE_P(Faults, StorageFaultTest,
                         ::testing::Values(Fault::kReadOnly, Fault::kLocked, Fault::kDiskFull),
                         [](const auto& info) {
                           switch (info.param) {
                             case Fault::kReadOnly:
                               return std::string("ReadOnly");
                             case Fault::kLocked:
                               return std::string("Locked");
                             default:
                               return std::string("DiskFull");
                           }
                         });

TEST(DecisionHubStorageTest, ALockedDatabaseCostsARoundOneBusyTimeoutNotOnePerRobot) {
  StoredHub h;
  std::vector<std::shared_ptr<FakeSink>> sinks;
  std::vector<SessionId> ids;
  for (int k = 0; k < 3; ++k) {
    sinks.push_back(std::make_shared<FakeSink>());
    ids.push_back(h.hub.Open(sinks.back()));
    h.hub.Receive(ids.back(), Hello("r" + std::to_string(k), 3));
    sinks.back()->Take();
  }
  for (int k = 0; k < 3; ++k) h.hub.Receive(ids[k], Observation(k, 0.0, {1.0 * k, 0.0, 0.0}, 3.0f));
  h.store.InjectFaultForTesting(Fault::kLocked);
  const int64_t failures = h.hub.storage_failures();
  for (int k = 0; k < 3; ++k) h.hub.Receive(ids[k], Request(k, 0.5));
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(sinks[k]->Take().error().code(), Error::STORAGE_UNAVAILABLE) << k;
  }
  EXPECT_EQ(h.hub.storage_failures(), failures + 1) << "one write waited, the others failed fast";
  h.store.InjectFaultForTesting(Fault::kNone);
  for (int k = 0; k < 3; ++k) {
    h.hub.Receive(ids[k], Request(k, 0.6));
    const wire::ServerMessage goal = sinks[k]->Take();
    ASSERT_TRUE(goal.has_goal()) << goal.DebugString();
    EXPECT_EQ(goal.goal().step(), 1u);
  }
  EXPECT_EQ(h.Decisions(), 3u);
}

TEST(DecisionHubStorageTest, ARobotJoiningWhileStorageFailsIsStoredBeforeItsFirstGoal) {
  StoredHub h;
  auto a = std::make_shared<FakeSink>();
  auto b = std::make_shared<FakeSink>();
  const SessionId sa = h.hub.Open(a);
  const SessionId sb = h.hub.Open(b);
  h.hub.Receive(sa, Hello("a", 2));
  ASSERT_TRUE(a->Take().has_welcome());
  h.store.InjectFaultForTesting(Fault::kReadOnly);
  h.hub.Receive(sb, Hello("b", 2));  // joins the open episode; its robots row is not stored
  ASSERT_TRUE(b->Take().has_welcome());
  EXPECT_EQ(h.store.ListRobots(h.Episode()).size(), 1u);
  h.store.InjectFaultForTesting(Fault::kNone);
  h.hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  h.hub.Receive(sb, Observation(1, 0.0, {1.0, 0.0, 0.0}, 3.0f));
  h.hub.Receive(sa, Request(0, 0.5));
  h.hub.Receive(sb, Request(1, 0.5));
  EXPECT_TRUE(a->Take().has_goal());
  EXPECT_TRUE(b->Take().has_goal());
  EXPECT_EQ(h.store.ListRobots(h.Episode()).size(), 2u);
  EXPECT_EQ(h.Decisions(), 2u);
}

TEST(DecisionHubStorageTest, AHelloThatWouldStartAnUnstorableEpisodeIsRefusedAndMayComeAgain) {
  StoredHub h;
  h.store.InjectFaultForTesting(Fault::kReadOnly);
  auto a = std::make_shared<FakeSink>();
  const SessionId s = h.hub.Open(a);
  h.hub.Receive(s, Hello("a"));
  const wire::ServerMessage refused = a->Take();
  ASSERT_TRUE(refused.has_error());
  EXPECT_EQ(refused.error().code(), Error::STORAGE_UNAVAILABLE);
  EXPECT_FALSE(a->closed);
  EXPECT_EQ(h.hub.robot_count(), 0);
  h.store.InjectFaultForTesting(Fault::kNone);
  h.hub.Receive(s, Hello("a"));
  const wire::ServerMessage welcome = a->Take();
  ASSERT_TRUE(welcome.has_welcome());
  EXPECT_EQ(welcome.welcome().episode_id(), static_cast<uint64_t>(h.Episode().value));
}

TEST(DecisionHubStorageTest, AnEpisodeEndThatCannotBeStoredIsStoredOnceStorageIsBack) {
  StoredHub h;
  auto a = std::make_shared<FakeSink>();
  const SessionId s = h.hub.Open(a);
  h.hub.Receive(s, Hello("a"));
  h.hub.Receive(s, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  h.hub.Receive(s, Request(0, 0.5));
  a->sent.clear();
  h.store.InjectFaultForTesting(Fault::kLocked);
  h.hub.Closed(s);  // the fleet leaves: the episode ends
  ASSERT_EQ(h.hub.unstored_writes().size(), 1u);
  EXPECT_NE(h.hub.unstored_writes()[0].find("end of episode"), std::string::npos);
  EXPECT_EQ(h.store.GetEpisode(h.Episode())->status, EpisodeStatus::kRunning);
  h.clock.now += std::chrono::seconds(2);
  h.hub.CheckTimeouts();  // still locked
  EXPECT_EQ(h.hub.unstored_writes().size(), 1u);
  h.store.InjectFaultForTesting(Fault::kNone);
  h.hub.CheckTimeouts();  // retried once a second at most
  EXPECT_EQ(h.hub.unstored_writes().size(), 1u);
  h.clock.now += std::chrono::seconds(2);
  h.hub.CheckTimeouts();
  EXPECT_TRUE(h.hub.unstored_writes().empty());
  EXPECT_NE(h.store.GetEpisode(h.Episode())->status, EpisodeStatus::kRunning);
  EXPECT_TRUE(h.store.LoadMapSnapshot(h.Episode()).has_value());
}

// A fleet that reports it stalled is stored as stalled, not as no_frontier (issue 9, item 14).
TEST(DecisionHubStorageTest, AStalledFleetIsStoredAsStalled) {
  StoredHub h;
  auto a = std::make_shared<FakeSink>();
  const SessionId s = h.hub.Open(a);
  h.hub.Receive(s, Hello("a"));
  wire::ClientMessage report;
  report.mutable_report()->set_robot_id(0);
  report.mutable_report()->set_end(wire::EpisodeReport::STALLED);
  report.mutable_report()->set_steps(3);
  report.mutable_report()->set_true_coverage(0.5);
  h.hub.Receive(s, report);
  h.hub.Closed(s);
  EXPECT_EQ(h.store.GetEpisode(h.Episode())->status, EpisodeStatus::kStalled);
}

TEST(DecisionHubStorageTest, ThePoseStreamAndScansAreStoredDecimatedByStamp) {
  HubConfig config = Config();
  config.recording = {.pose_interval_s = 0.5, .scans = true};
  StoredHub h(config);
  auto a = std::make_shared<FakeSink>();
  const SessionId s = h.hub.Open(a);
  h.hub.Receive(s, Hello("a", 1));
  ASSERT_TRUE(a->Take().has_welcome());
  for (int k = 0; k < 6; ++k) h.hub.Receive(s, Observation(0, 0.25 * k, {0.1 * k, 0, 0}, 2.0f));
  h.hub.Receive(s, Request(0, 1.5));
  ASSERT_TRUE(a->Take().has_goal());
  // Stored with the round: stamps 0, 0.5 and 1.0 of 0, 0.25, ..., 1.25.
  std::vector<StoredPose> poses = h.store.ListPoses(h.Episode());
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[1].stamp_s, 0.5);
  EXPECT_NEAR(poses[2].pose.x, 0.4, 1e-12);
  ASSERT_EQ(h.store.ListScans(h.Episode()).size(), 3u);
  EXPECT_FLOAT_EQ(h.store.ListScans(h.Episode())[0].scan.ranges[0], 2.0f);
  // ... and at the episode's end.
  h.hub.Receive(s, Observation(0, 2.0, {1, 1, 0}, 2.0f));
  h.hub.Closed(s);
  poses = h.store.ListPoses(h.Episode());
  ASSERT_EQ(poses.size(), 4u);
  EXPECT_EQ(poses[3].pose, (Pose2{1, 1, 0}));
}

// ---------------------------------------------------------------------------------------
// Limits from outside (issue 9).

TEST(DecisionHubTest, ARobotOverTheQueuedBytesLimitIsDroppedWithQueueFull) {
  HubConfig c = Config();
  c.max_queued_bytes_per_robot = 64 * 1024;
  DecisionHub hub(c, nullptr, std::nullopt);
  auto a = std::make_shared<FakeSink>();
  auto b = std::make_shared<FakeSink>();
  const SessionId sa = hub.Open(a);
  const SessionId sb = hub.Open(b);
  hub.Receive(sa, Hello("flood", 2));
  hub.Receive(sb, Hello("calm", 2));
  a->Take();
  b->Take();
  hub.Receive(sb, Observation(1, 0.0, {1.0, 0.0, 0.0}, 3.0f));
  // "flood" never asks for a goal; its scans wait for a round that never comes.
  int sent = 0;
  while (!a->closed && sent < 1000) {
    hub.Receive(sa, Observation(0, sent * 0.1, {0.0, 0.0, 0.0}, 3.0f));
    ++sent;
    EXPECT_LE(hub.queued_bytes(), 2 * c.max_queued_bytes_per_robot);
  }
  ASSERT_TRUE(a->closed);
  EXPECT_LT(sent, 100);
  ASSERT_EQ(a->sent.size(), 1u) << "one error";
  EXPECT_EQ(a->Take().error().code(), Error::QUEUE_FULL);
  EXPECT_EQ(hub.robot_count(), 1);
  EXPECT_LE(hub.queued_bytes(), 4096u) << "only calm's observation is left";
  hub.Receive(sb, Request(1, 1.0));
  EXPECT_TRUE(b->Take().has_goal()) << "the round no longer waits for the dropped robot";
}

TEST(DecisionHubTest, AFleetSizeOverMaxRobotsIsRefusedNamingBoth) {
  HubConfig c = Config();
  c.max_robots = 4;
  DecisionHub hub(c, nullptr, std::nullopt);
  auto a = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(a), Hello("a", 4294967295u));
  const wire::Error e = a->Take().error();
  EXPECT_EQ(e.code(), Error::BAD_VALUE);
  EXPECT_NE(e.message().find("hello.fleet_size"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("4294967295"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("max_robots of 4"), std::string::npos) << e.message();
  auto b = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(b), Hello("b", 4));
  EXPECT_TRUE(b->Take().has_welcome());
}

TEST(DecisionHubTest, TheFirstRoundWaitsForTheFleetAtMostTheFirstRoundTimeout) {
  HubConfig c = Config();
  c.first_round_timeout_s = 5.0;
  c.silence_timeout_s = 100.0;
  Clock clock;
  DecisionHub hub(c, nullptr, std::nullopt, clock.fn());
  auto a = std::make_shared<FakeSink>();
  const SessionId sa = hub.Open(a);
  hub.Receive(sa, Hello("a", 3));  // two more announced, one comes
  auto b = std::make_shared<FakeSink>();
  const SessionId sb = hub.Open(b);
  hub.Receive(sb, Hello("b", 3));
  a->Take();
  b->Take();
  hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}, 3.0f));
  hub.Receive(sb, Observation(1, 0.0, {1.0, 0.0, 0.0}, 3.0f));
  hub.Receive(sa, Request(0, 0.0));
  hub.Receive(sb, Request(1, 0.0));
  clock.now += std::chrono::seconds(4);
  hub.CheckTimeouts();
  EXPECT_TRUE(a->sent.empty()) << "still waiting for the third robot";
  clock.now += std::chrono::seconds(2);
  hub.CheckTimeouts();
  EXPECT_TRUE(a->Take().has_goal());
  EXPECT_TRUE(b->Take().has_goal());
}

TEST(DecisionHubTest, AMapHintResolutionOutOfRangeIsRefused) {
  for (double res : {1e200, 1e-9, 50.0}) {
    DecisionHub hub(Config(), nullptr, std::nullopt);
    wire::ClientMessage m = Hello("a");
    m.mutable_hello()->mutable_map_hint()->set_resolution(res);
    auto a = std::make_shared<FakeSink>();
    hub.Receive(hub.Open(a), m);
    const wire::ServerMessage reply = a->Take();
    ASSERT_TRUE(reply.has_error()) << res;
    EXPECT_EQ(reply.error().code(), Error::BAD_VALUE);
    EXPECT_NE(reply.error().message().find("hello.map_hint.resolution"), std::string::npos)
        << reply.error().message();
  }
}

TEST(DecisionHubTest, ABeamCountWhoseObservationCannotFitTheFrameLimitIsRefusedAtHello) {
  DecisionHub hub(Config(), nullptr, std::nullopt);  // 64 KiB frames
  wire::ClientMessage m = Hello("a");
  m.mutable_hello()->mutable_spec()->mutable_lidar()->set_beams(65536);
  auto a = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(a), m);
  const wire::Error e = a->Take().error();
  EXPECT_EQ(e.code(), Error::BAD_VALUE);
  EXPECT_NE(e.message().find("hello.spec.lidar.beams"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("65536 bytes"), std::string::npos) << e.message();
  // The most that fits, as the message says, is admitted, and its observations are taken.
  const size_t at = e.message().find("at most ");
  ASSERT_NE(at, std::string::npos);
  const int fit = std::stoi(e.message().substr(at + 8));
  EXPECT_GT(fit, 16000);
  EXPECT_LT(fit, 16384);
  wire::ClientMessage ok = Hello("b");
  ok.mutable_hello()->mutable_spec()->mutable_lidar()->set_beams(static_cast<uint32_t>(fit));
  auto b = std::make_shared<FakeSink>();
  const SessionId sb = hub.Open(b);
  hub.Receive(sb, ok);
  ASSERT_TRUE(b->Take().has_welcome());
  RobotSpec spec;
  spec.lidar.beams = fit;
  wire::ClientMessage obs;
  *obs.mutable_observation() = wire::ToWire(
      wire::ObservationInfo{RobotId(0), 1e9, {-1.5, -2.5, 3.0}, ScanWithWallAt(spec, 3.5f)});
  obs.mutable_observation()->set_robot_id(0);
  EXPECT_LE(obs.ByteSizeLong(), 65536u) << "the largest observation fits the frame limit";
}

TEST(DecisionHubTest, FailedAuthenticationBacksOffPerPeer) {
  HubConfig c = Config();
  c.fleet_token = "s3cret";
  c.auth_failures_before_backoff = 3;
  c.auth_backoff_s = 2.0;
  Clock clock;
  DecisionHub hub(c, nullptr, std::nullopt, clock.fn());
  const auto hello = [&](const std::string& peer, const std::string& name,
                         const std::string& token) {
    auto sink = std::make_shared<FakeSink>(/*loopback=*/false, peer);
    hub.Receive(hub.Open(sink), Hello(name, 0, token));
    return sink->Take();
  };
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(hello("tcp 10.0.0.1", "x", "guess").error().code(), Error::BAD_TOKEN);
  }
  // Refused unchecked now, even with the right token.
  const wire::ServerMessage refused = hello("tcp 10.0.0.1", "x", "s3cret");
  ASSERT_TRUE(refused.has_error());
  EXPECT_EQ(refused.error().code(), Error::BAD_TOKEN);
  EXPECT_NE(refused.error().message().find("failed authentications"), std::string::npos)
      << refused.error().message();
  // Another peer is not affected.
  EXPECT_TRUE(hello("tcp 10.0.0.2", "y", "s3cret").has_welcome());
  // After the back-off the peer is checked again; one more failure doubles it.
  clock.now += std::chrono::milliseconds(2100);
  EXPECT_EQ(hello("tcp 10.0.0.1", "x", "guess").error().code(), Error::BAD_TOKEN);
  clock.now += std::chrono::milliseconds(2100);
  EXPECT_NE(hello("tcp 10.0.0.1", "x", "s3cret").error().message().find("refused"),
            std::string::npos);
  clock.now += std::chrono::milliseconds(2100);
  EXPECT_TRUE(hello("tcp 10.0.0.1", "x", "s3cret").has_welcome());
}

TEST(DecisionHubTest, GoalsWithoutATargetStillAdvanceTheStep) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  // A map of 1 m x 1 m that the first scan sees whole: nothing is left to explore.
  wire::ClientMessage hello = Hello("a");
  wire::HelloInfo h = wire::FromWire(hello.hello()).value();
  h.map_hint = GridGeometry(0.1, {-0.5, -0.5}, {10, 10});
  *hello.mutable_hello() = wire::ToWire(h);
  auto a = std::make_shared<FakeSink>();
  const SessionId s = hub.Open(a);
  hub.Receive(s, hello);
  a->Take();
  for (int n = 1; n <= 3; ++n) {
    hub.Receive(s, Observation(0, n, {0.0, 0.0, 0.0}, 3.0f));
    hub.Receive(s, Request(0, n + 0.5));
    const wire::ServerMessage goal = a->Take();
    ASSERT_TRUE(goal.has_goal());
    EXPECT_FALSE(goal.goal().has_target()) << "nothing left to explore";
    EXPECT_EQ(goal.goal().no_target_reason(), wire::Goal::NO_FRONTIER) << "and it says so";
    EXPECT_EQ(goal.goal().step(), static_cast<uint32_t>(n)) << "the robot's n-th goal";
  }
}

TEST(DecisionHubStorageTest, TheLogNamesEpisodesByTheirWelcomeEpisodeId) {
  std::ostringstream log;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log);
  auto previous = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", sink));
  {
    StoredHub h;
    auto a = std::make_shared<FakeSink>();
    h.hub.Receive(h.hub.Open(a), Hello("a"));
    const uint64_t id = a->Take().welcome().episode_id();
    ASSERT_NE(id, 0u);
    EXPECT_NE(log.str().find("episode " + std::to_string(id) + " started"), std::string::npos)
        << log.str();
    EXPECT_NE(log.str().find("joined episode " + std::to_string(id) + " "), std::string::npos)
        << log.str();
  }
  spdlog::set_default_logger(previous);
}

// Transport security (issue 13): a peer with a verified certificate.

std::shared_ptr<FakeSink> CertifiedSink(const std::string& name, const std::string& role,
                                        const std::string& peer = "tcp 10.0.0.9") {
  auto sink = std::make_shared<FakeSink>(/*loopback=*/false, peer);
  sink->certificate = SessionSink::Certificate{name, role};
  return sink;
}

TEST(DecisionHubTest, ACertificateAdmitsItsOwnRobotWithoutTheToken) {
  HubConfig c = Config();
  c.fleet_token = "s3cret";
  DecisionHub hub(c, nullptr, std::nullopt);
  auto sink = CertifiedSink("robot_a", "robot");
  hub.Receive(hub.Open(sink), Hello("robot_a"));
  EXPECT_TRUE(sink->Take().has_welcome());
}

TEST(DecisionHubTest, ACertificateRefusesAnotherRobotsNameAndCountsAsAFailedAuthentication) {
  HubConfig c = Config();
  c.auth_failures_before_backoff = 2;
  Clock clock;
  DecisionHub hub(c, nullptr, std::nullopt, clock.fn());
  for (int k = 0; k < 2; ++k) {
    auto sink = CertifiedSink("robot_a", "robot");
    hub.Receive(hub.Open(sink), Hello("robot_b"));
    const wire::ServerMessage m = sink->Take();
    ASSERT_TRUE(m.has_error());
    EXPECT_EQ(m.error().code(), Error::BAD_TOKEN);
    EXPECT_NE(m.error().message().find("certificate is robot \"robot_a\"'s"), std::string::npos)
        << m.error().message();
    EXPECT_TRUE(sink->closed);
  }
  EXPECT_TRUE(hub.InAuthBackoff("tcp 10.0.0.9"));
  EXPECT_FALSE(hub.InAuthBackoff("tcp 10.0.0.8"));
  clock.now += std::chrono::seconds(2);
  EXPECT_FALSE(hub.InAuthBackoff("tcp 10.0.0.9"));
}

TEST(DecisionHubTest, RolesAreKeptApart) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto op_as_robot = CertifiedSink("alice", "operator");
  hub.Receive(hub.Open(op_as_robot), Hello("alice"));
  EXPECT_NE(op_as_robot->Take().error().message().find("is not a robot's"), std::string::npos);
  auto robot_as_op = CertifiedSink("robot_a", "robot", "tcp 10.0.0.10");
  wire::ClientMessage hello;
  hello.mutable_operator_hello()->set_protocol_version(wire::kProtocolVersion);
  hub.Receive(hub.Open(robot_as_op), hello);
  EXPECT_NE(robot_as_op->Take().error().message().find("is not an operator's"), std::string::npos);
  auto op = CertifiedSink("alice", "operator", "tcp 10.0.0.11");
  hub.Receive(hub.Open(op), hello);
  EXPECT_TRUE(op->Take().has_operator_welcome());
}

TEST(DecisionHubTest, RefuseAuthenticationAnswersOnlyAPeerThatCanReadIt) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto tls = std::make_shared<FakeSink>(false, "tcp 10.0.0.12");
  hub.RefuseAuthentication(hub.Open(tls), "TLS handshake failed: x", /*answer=*/false);
  EXPECT_TRUE(tls->sent.empty());
  EXPECT_TRUE(tls->closed);
  auto plain = std::make_shared<FakeSink>(false, "tcp 10.0.0.13");
  hub.RefuseAuthentication(hub.Open(plain), "plaintext: this server requires TLS", true);
  const wire::ServerMessage m = plain->Take();
  EXPECT_EQ(m.error().code(), Error::BAD_TOKEN);
  EXPECT_TRUE(plain->closed);
}

}  // namespace
}  // namespace vorex
