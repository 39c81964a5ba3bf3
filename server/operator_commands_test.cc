// The hub's operator side (server/operator_commands.cc) against fake sessions: every command,
// its answer, its effect on the robots' goals and its event.

#include <gtest/gtest.h>
#include <unistd.h>

#include <deque>
#include <filesystem>
#include <random>

#include "proto/framing.h"
#include "server/decision_hub.h"

namespace vorex {
namespace {

using wire::Error;

class FakeSink final : public SessionSink {
 public:
  explicit FakeSink(bool loopback = true) : loopback_(loopback) {}
  void Send(const wire::ServerMessage& message) override { sent.push_back(message); }
  void Close() override { closed = true; }
  bool IsLoopback() const override { return loopback_; }
  std::string Describe() const override { return "fake:1"; }

  wire::ServerMessage Take() {
    EXPECT_FALSE(sent.empty());
    if (sent.empty()) return {};
    wire::ServerMessage m = sent.front();
    sent.pop_front();
    return m;
  }
  // The kinds of the events received so far, taken.
  std::vector<wire::FleetEvent::Kind> TakeEvents() {
    std::vector<wire::FleetEvent::Kind> kinds;
    std::deque<wire::ServerMessage> rest;
    for (const auto& m : sent) {
      if (m.has_event()) {
        kinds.push_back(m.event().kind());
      } else {
        rest.push_back(m);
      }
    }
    sent = rest;
    return kinds;
  }
  std::deque<wire::ServerMessage> sent;
  bool closed = false;

 private:
  bool loopback_;
};

LaserScan Scan(float range) {
  const RobotSpec spec;
  LaserScan scan;
  scan.angle_min = spec.lidar.angle_min;
  scan.angle_increment = spec.lidar.angle_increment();
  scan.range_min = spec.lidar.range_min;
  scan.range_max = spec.lidar.range_max;
  scan.ranges.assign(static_cast<size_t>(spec.lidar.beams), range);
  return scan;
}

wire::ClientMessage Hello(const std::string& name, Pose2 start = {0.0, 0.0, 0.0},
                          uint32_t version = wire::kProtocolVersion) {
  wire::HelloInfo h;
  h.protocol_version = version;
  h.robot_name = name;
  h.start_pose = start;
  h.map_hint = GridGeometry(0.1, {-8.0, -8.0}, {160, 160});
  wire::ClientMessage m;
  *m.mutable_hello() = wire::ToWire(h);
  return m;
}

// Every beam reads its maximum range: free space all around, frontiers at its edge.
const float kOpen = static_cast<float>(RobotSpec().lidar.range_max);

wire::ClientMessage Observation(int robot, double stamp, Pose2 pose) {
  wire::ClientMessage m;
  *m.mutable_observation() =
      wire::ToWire(wire::ObservationInfo{RobotId(robot), stamp, pose, Scan(kOpen)});
  return m;
}

wire::ClientMessage Request(int robot, double stamp) {
  wire::ClientMessage m;
  *m.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{RobotId(robot), stamp});
  return m;
}

wire::ClientMessage Outcome(int robot, GoalStatus status, double stamp) {
  wire::ClientMessage m;
  *m.mutable_goal_outcome() = wire::ToWire(wire::OutcomeInfo{RobotId(robot), status, stamp});
  return m;
}

wire::ClientMessage OperatorHello(const std::string& token = "", bool watch = true) {
  wire::ClientMessage m;
  m.mutable_operator_hello()->set_protocol_version(wire::kProtocolVersion);
  m.mutable_operator_hello()->set_operator_token(token);
  m.mutable_operator_hello()->set_watch(watch);
  return m;
}

wire::ClientMessage Command(wire::OperatorCommand::Action action, const std::string& robot = "",
                            double coverage = 0.0, uint64_t id = 7) {
  wire::ClientMessage m;
  m.mutable_command()->set_request_id(id);
  m.mutable_command()->set_action(action);
  m.mutable_command()->set_robot(robot);
  m.mutable_command()->set_target_coverage(coverage);
  return m;
}

HubConfig Config() {
  HubConfig c;
  c.strategy = "nearest";
  return c;
}

// A hub with two robots "a" (session sa, id 0) and "b" (sb, id 1) that have each sent a scan,
// and a watching operator "op".
struct Fleet {
  explicit Fleet(HubConfig config = Config(), RunStore* store = nullptr,
                 std::optional<RunId> run = std::nullopt)
      : hub(std::move(config), store, run) {
    sa = hub.Open(a);
    sb = hub.Open(b);
    so = hub.Open(op);
    hub.Receive(so, OperatorHello());
    EXPECT_TRUE(op->Take().has_operator_welcome());
    hub.Receive(sa, Hello("a", {0.0, 0.0, 0.0}));
    hub.Receive(sb, Hello("b", {1.0, 0.0, 0.0}));
    EXPECT_TRUE(a->Take().has_welcome());
    EXPECT_TRUE(b->Take().has_welcome());
    hub.Receive(sa, Observation(0, 0.0, {0.0, 0.0, 0.0}));
    hub.Receive(sb, Observation(1, 0.0, {1.0, 0.0, 0.0}));
    op->TakeEvents();  // the episode's start and the robots' joining
  }
  // Sends "command" and returns the answer (a CommandAck or an Error), the events dropped.
  wire::ServerMessage Do(const wire::ClientMessage& command) {
    hub.Receive(so, command);
    op->TakeEvents();
    return op->Take();
  }
  DecisionHub hub;
  std::shared_ptr<FakeSink> a = std::make_shared<FakeSink>();
  std::shared_ptr<FakeSink> b = std::make_shared<FakeSink>();
  std::shared_ptr<FakeSink> op = std::make_shared<FakeSink>();
  SessionId sa = 0, sb = 0, so = 0;
};

TEST(OperatorTest, WithoutAnOperatorTokenOnlyLoopbackOperatorsAreAdmitted) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto remote = std::make_shared<FakeSink>(/*loopback=*/false);
  hub.Receive(hub.Open(remote), OperatorHello());
  const wire::ServerMessage refused = remote->Take();
  ASSERT_TRUE(refused.has_error());
  EXPECT_EQ(refused.error().code(), Error::BAD_TOKEN);
  EXPECT_TRUE(remote->closed);
  auto local = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(local), OperatorHello("anything"));
  EXPECT_TRUE(local->Take().has_operator_welcome());
}

TEST(OperatorTest, TheOperatorTokenIsCheckedAndIsNotTheFleetToken) {
  HubConfig c = Config();
  c.fleet_token = "fleet";
  c.operator_token = "boss";
  DecisionHub hub(c, nullptr, std::nullopt);
  auto wrong = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(wrong), OperatorHello("fleet"));
  const wire::ServerMessage refused = wrong->Take();
  ASSERT_TRUE(refused.has_error());
  EXPECT_EQ(refused.error().code(), Error::BAD_TOKEN);
  EXPECT_NE(refused.error().message().find("operator_hello.operator_token"), std::string::npos);
  EXPECT_TRUE(wrong->closed);
  auto right = std::make_shared<FakeSink>(/*loopback=*/false);
  hub.Receive(hub.Open(right), OperatorHello("boss"));
  EXPECT_TRUE(right->Take().has_operator_welcome());
}

TEST(OperatorTest, AVersionOneRobotIsWelcomedInVersionOneAndAnOperatorNeedsVersionTwo) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto robot = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(robot), Hello("old", {0.0, 0.0, 0.0}, 1));
  const wire::ServerMessage welcome = robot->Take();
  ASSERT_TRUE(welcome.has_welcome());
  EXPECT_EQ(welcome.welcome().protocol_version(), 1u);
  auto op = std::make_shared<FakeSink>();
  wire::ClientMessage hello = OperatorHello();
  hello.mutable_operator_hello()->set_protocol_version(1);
  hub.Receive(hub.Open(op), hello);
  const wire::ServerMessage refused = op->Take();
  ASSERT_TRUE(refused.has_error());
  EXPECT_EQ(refused.error().code(), Error::BAD_VALUE);
  EXPECT_NE(refused.error().message().find("operator_hello.protocol_version"), std::string::npos);
}

TEST(OperatorTest, ARobotSessionCannotCommandAndAnOperatorCannotActAsARobot) {
  Fleet f;
  f.hub.Receive(f.sa, Command(wire::OperatorCommand::PAUSE));
  EXPECT_EQ(f.a->Take().error().code(), Error::NOT_REGISTERED);
  f.hub.Receive(f.so, Request(0, 1.0));
  EXPECT_EQ(f.op->Take().error().code(), Error::NOT_REGISTERED);
}

TEST(OperatorTest, PauseAnswersPausedUntilResumedThenTheRoundGoesOn) {
  Fleet f;
  f.hub.Receive(f.sa, Request(0, 1.0));
  EXPECT_TRUE(f.a->sent.empty()) << "the round waits for b";
  f.hub.Receive(f.so, Command(wire::OperatorCommand::PAUSE));
  EXPECT_EQ(f.op->TakeEvents(),
            (std::vector{wire::FleetEvent::PAUSED, wire::FleetEvent::GOAL_GIVEN}));
  const wire::ServerMessage ack = f.op->Take();
  ASSERT_TRUE(ack.has_command_ack()) << ack.DebugString();
  EXPECT_EQ(ack.command_ack().request_id(), 7u);
  const wire::ServerMessage paused = f.a->Take();
  ASSERT_TRUE(paused.has_goal());
  EXPECT_FALSE(paused.goal().has_target());
  EXPECT_EQ(paused.goal().no_target_reason(), wire::Goal::PAUSED);
  EXPECT_EQ(paused.goal().step(), 0u) << "nothing was decided";
  f.hub.Receive(f.sb, Request(1, 1.0));
  EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::PAUSED);
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::RESUME)).has_command_ack());
  f.hub.Receive(f.sa, Request(0, 1.2));
  EXPECT_TRUE(f.a->sent.empty()) << "a sync round again: it waits for b";
  f.hub.Receive(f.sb, Request(1, 1.2));
  const wire::ServerMessage ga = f.a->Take();
  ASSERT_TRUE(ga.has_goal());
  EXPECT_EQ(ga.goal().step(), 1u) << "the first decision round, after the pause";
  EXPECT_TRUE(f.b->Take().has_goal());
  const auto events = f.op->TakeEvents();
  EXPECT_EQ(std::count(events.begin(), events.end(), wire::FleetEvent::GOAL_GIVEN), 2);
  EXPECT_EQ(events.back(), wire::FleetEvent::COVERAGE);
}

TEST(OperatorTest, ReturnHomeSendsEachRobotToItsStartPoseThenSaysReturnedHome) {
  Fleet f;
  f.hub.Receive(f.sa, Observation(0, 0.5, {2.0, 1.0, 0.0}));
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::RETURN_HOME)).has_command_ack());
  f.hub.Receive(f.sa, Request(0, 1.0));
  const wire::ServerMessage home = f.a->Take();
  ASSERT_TRUE(home.has_goal());
  ASSERT_TRUE(home.goal().has_target()) << "its start pose";
  EXPECT_EQ(home.goal().target().x(), 0.0);
  EXPECT_EQ(home.goal().target().y(), 0.0);
  EXPECT_EQ(home.goal().step(), 1u);
  // b is at its start pose already.
  f.hub.Receive(f.sb, Request(1, 1.0));
  EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::RETURNED_HOME);
  f.hub.Receive(f.sa, Observation(0, 2.0, {0.1, 0.0, 0.0}));
  f.hub.Receive(f.sa, Outcome(0, GoalStatus::kReached, 2.0));
  f.hub.Receive(f.sa, Request(0, 2.1));
  const wire::ServerMessage done = f.a->Take();
  EXPECT_FALSE(done.goal().has_target());
  EXPECT_EQ(done.goal().no_target_reason(), wire::Goal::RETURNED_HOME);
}

TEST(OperatorTest, OdomRobotsAreSentHomeToTheirFirstPoseInTheFrameTheyAreIn) {
  // Two robots without start poses: "o" defines map (its odom frame is map), "p" is not
  // aligned (open scans give the registration no obstacle to match). Neither started at its
  // odom origin.
  DecisionHub hub(Config(), nullptr, std::nullopt);
  const auto o = std::make_shared<FakeSink>(), p = std::make_shared<FakeSink>();
  const auto op = std::make_shared<FakeSink>();
  const SessionId so = hub.Open(o), sp = hub.Open(p), sop = hub.Open(op);
  hub.Receive(sop, OperatorHello());
  wire::ClientMessage hello_o = Hello("o"), hello_p = Hello("p");
  hello_o.mutable_hello()->clear_start_pose();
  hello_p.mutable_hello()->clear_start_pose();
  hub.Receive(so, hello_o);
  hub.Receive(sp, hello_p);
  ASSERT_TRUE(o->Take().has_welcome());
  ASSERT_TRUE(p->Take().has_welcome());
  hub.Receive(so, Observation(0, 0.0, {3.0, 2.0, 0.5}));
  hub.Receive(sp, Observation(1, 0.0, {-4.0, 1.0, 0.3}));
  hub.Receive(so, Observation(0, 1.0, {5.0, 2.0, 0.0}));
  hub.Receive(sp, Observation(1, 1.0, {-2.0, 1.0, 0.0}));
  hub.Receive(sop, Command(wire::OperatorCommand::RETURN_HOME));
  hub.Receive(so, Request(0, 1.5));
  hub.Receive(sp, Request(1, 1.5));
  const auto goal_of = [](FakeSink& sink) {
    for (const wire::ServerMessage& m : sink.sent) {
      if (m.has_goal()) return m.goal();
    }
    ADD_FAILURE() << "no goal";
    return wire::Goal();
  };
  const wire::Goal home_o = goal_of(*o), home_p = goal_of(*p);
  ASSERT_TRUE(home_o.has_target());
  EXPECT_EQ(home_o.frame(), wire::Goal::MAP);
  EXPECT_DOUBLE_EQ(home_o.target().x(), 3.0);
  EXPECT_DOUBLE_EQ(home_o.target().y(), 2.0);
  EXPECT_DOUBLE_EQ(home_o.odom_target().x(), 3.0);
  ASSERT_TRUE(home_p.has_target());
  EXPECT_EQ(home_p.frame(), wire::Goal::ODOM);
  EXPECT_DOUBLE_EQ(home_p.target().x(), -4.0);
  EXPECT_DOUBLE_EQ(home_p.target().y(), 1.0);
  EXPECT_DOUBLE_EQ(home_p.odom_target().x(), -4.0);
  // Back at its first pose, in its own frame: home.
  o->sent.clear();
  hub.Receive(so, Observation(0, 2.0, {3.05, 2.0, 0.0}));
  hub.Receive(so, Outcome(0, GoalStatus::kReached, 2.0));
  hub.Receive(so, Request(0, 2.1));
  const wire::Goal done = goal_of(*o);
  EXPECT_FALSE(done.has_target());
  EXPECT_EQ(done.no_target_reason(), wire::Goal::RETURNED_HOME);
}

TEST(OperatorTest, ARetiredRobotGetsOutOfServiceAndTheRoundGoesOnWithoutIt) {
  Fleet f;
  f.hub.Receive(f.sa, Request(0, 1.0));
  const wire::ServerMessage ack = f.Do(Command(wire::OperatorCommand::RETIRE, "b"));
  ASSERT_TRUE(ack.has_command_ack()) << ack.DebugString();
  // a's round waited for b only: it goes on at once.
  const wire::ServerMessage ga = f.a->Take();
  ASSERT_TRUE(ga.has_goal());
  EXPECT_EQ(ga.goal().step(), 1u);
  f.hub.Receive(f.sb, Request(1, 1.0));
  const wire::ServerMessage gb = f.b->Take();
  EXPECT_FALSE(gb.goal().has_target());
  EXPECT_EQ(gb.goal().no_target_reason(), wire::Goal::OUT_OF_SERVICE);
  // Back in service by id: the next round waits for it again.
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::RESTORE, "1")).has_command_ack());
  f.hub.Receive(f.sa, Outcome(0, GoalStatus::kReached, 1.5));
  f.hub.Receive(f.sa, Request(0, 2.0));
  EXPECT_TRUE(f.a->sent.empty()) << "the round waits for b, back in service";
  f.hub.Receive(f.sb, Request(1, 2.0));
  EXPECT_TRUE(f.a->Take().has_goal());
  EXPECT_EQ(f.b->Take().goal().step(), 1u) << "b's first decided goal";
}

TEST(OperatorTest, ATargetCoverageMakesTheRobotsDone) {
  Fleet f;
  ASSERT_TRUE(
      f.Do(Command(wire::OperatorCommand::SET_TARGET_COVERAGE, "", 1e-6)).has_command_ack());
  f.hub.Receive(f.sa, Request(0, 1.0));
  f.hub.Receive(f.sb, Request(1, 1.0));
  EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::DONE);
  EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::DONE);
}

TEST(OperatorTest, ABadCommandIsAnsweredWithOneErrorNamingItAndTheSessionStays) {
  Fleet f;
  const auto refused = [&](const wire::ClientMessage& command, const std::string& names) {
    const wire::ServerMessage m = f.Do(command);
    ASSERT_TRUE(m.has_error()) << m.DebugString();
    EXPECT_EQ(m.error().code(), Error::BAD_COMMAND);
    EXPECT_EQ(m.error().request_id(), 7u);
    EXPECT_NE(m.error().message().find(names), std::string::npos) << m.error().message();
    EXPECT_FALSE(f.op->closed);
  };
  refused(Command(wire::OperatorCommand::RETIRE, "nobody"), "command.robot: no robot \"nobody\"");
  refused(Command(wire::OperatorCommand::RETIRE), "command.robot: missing");
  refused(Command(wire::OperatorCommand::SET_TARGET_COVERAGE, "", 1.5), "command.target_coverage");
  refused(Command(wire::OperatorCommand::SET_TARGET_COVERAGE, "", 0.0), "command.target_coverage");
  refused(Command(wire::OperatorCommand::ACTION_UNSPECIFIED), "command.action");
  // Still served.
  EXPECT_TRUE(f.Do(Command(wire::OperatorCommand::PAUSE)).has_command_ack());
}

TEST(OperatorTest, ACommandWithoutAnEpisodeSaysSo) {
  DecisionHub hub(Config(), nullptr, std::nullopt);
  auto op = std::make_shared<FakeSink>();
  const SessionId so = hub.Open(op);
  hub.Receive(so, OperatorHello());
  op->Take();
  hub.Receive(so, Command(wire::OperatorCommand::PAUSE));
  const wire::ServerMessage m = op->Take();
  ASSERT_TRUE(m.has_error());
  EXPECT_NE(m.error().message().find("no episode is open"), std::string::npos);
  wire::ClientMessage status;
  status.mutable_status_request()->set_request_id(3);
  hub.Receive(so, status);
  const wire::ServerMessage s = op->Take();
  ASSERT_TRUE(s.has_status());
  EXPECT_EQ(s.status().state(), wire::FleetStatus::NO_EPISODE);
  EXPECT_EQ(s.status().request_id(), 3u);
}

TEST(OperatorTest, TheStatusListsEveryRobotWithPoseStateAndGoal) {
  Fleet f;
  f.hub.Receive(f.sa, Request(0, 1.0));
  f.hub.Receive(f.sb, Request(1, 1.0));
  f.a->Take();
  f.hub.Receive(f.sb, Outcome(1, GoalStatus::kBlocked, 1.5));
  f.hub.Receive(f.sb, Request(1, 2.0));  // waits for a
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::RETIRE, "a")).has_command_ack());
  wire::ClientMessage request;
  request.mutable_status_request()->set_request_id(9);
  f.hub.Receive(f.so, request);
  f.op->TakeEvents();
  const wire::ServerMessage m = f.op->Take();
  ASSERT_TRUE(m.has_status());
  const wire::FleetStatus& s = m.status();
  EXPECT_EQ(s.state(), wire::FleetStatus::RUNNING);
  EXPECT_EQ(s.operators(), 1u);
  EXPECT_GT(s.known_share(), 0.0);
  ASSERT_EQ(s.robots_size(), 2);
  EXPECT_EQ(s.robots(0).name(), "a");
  EXPECT_EQ(s.robots(0).state(), wire::RobotStatus::OUT_OF_SERVICE);
  EXPECT_EQ(s.robots(1).name(), "b");
  EXPECT_EQ(s.robots(1).pose().x(), 1.0);
  EXPECT_EQ(s.robots(1).goals(), 2u);
  // The round went on without a: b was answered (its target, or why there is none).
  EXPECT_NE(s.robots(1).state(), wire::RobotStatus::WAITING) << s.DebugString();
  EXPECT_EQ(s.robots(1).has_goal(), s.robots(1).state() == wire::RobotStatus::DRIVING);
}

class TempDb {
 public:
  TempDb() {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() /
           ("vorex-operator-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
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

TEST(OperatorTest, StopTellsTheRobotsAndStoresTheEpisodeAsStopped) {
  TempDb dir;
  RunStore store(dir.file());
  const RunId run = store.CreateRun({"nearest", "test", "{}", ""});
  std::optional<EpisodeId> episode;
  {
    Fleet f(Config(), &store, run);
    episode = store.GetRun(run)->episodes.at(0).id;
    f.hub.Receive(f.sa, Request(0, 1.0));
    f.hub.Receive(f.so, Command(wire::OperatorCommand::STOP));
    EXPECT_EQ(f.op->TakeEvents(),
              (std::vector{wire::FleetEvent::STOPPED, wire::FleetEvent::EPISODE_ENDED,
                           wire::FleetEvent::GOAL_GIVEN}));
    ASSERT_TRUE(f.op->Take().has_command_ack());
    EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::STOPPED);
    EXPECT_EQ(store.GetEpisode(*episode)->status, EpisodeStatus::kStopped) << "stored at once";
    f.hub.Receive(f.sb, Request(1, 1.0));
    EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::STOPPED);
    const wire::ServerMessage again = f.Do(Command(wire::OperatorCommand::PAUSE));
    ASSERT_TRUE(again.has_error());
    EXPECT_NE(again.error().message().find("was stopped"), std::string::npos);
    wire::ClientMessage bye;
    bye.mutable_bye()->set_reason("done");
    f.hub.Receive(f.sa, bye);
    f.hub.Receive(f.sb, bye);
    EXPECT_EQ(f.hub.robot_count(), 0);
  }
  EXPECT_EQ(store.GetEpisode(*episode)->status, EpisodeStatus::kStopped)
      << "the robots leaving does not overwrite it";
}

// The reasons of the answers without target in the stored decisions, in order.
std::vector<std::string> StoredReasons(RunStore& store, EpisodeId episode, int robot) {
  std::vector<std::string> out;
  for (const StoredDecision& d : store.ListDecisions(episode)) {
    if (d.robot_index == robot && !d.target) out.emplace_back(ToString(d.no_target));
  }
  return out;
}

TEST(OperatorTest, EveryAnswerWithoutTargetIsStoredWithItsReasonOncePerChange) {
  TempDb dir;
  RunStore store(dir.file());
  const RunId run = store.CreateRun({"nearest", "test", "{}", ""});
  Fleet f(Config(), &store, run);
  const EpisodeId episode = store.GetRun(run)->episodes.at(0).id;
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::PAUSE)).has_command_ack());
  for (double t : {1.0, 1.2, 1.4}) {  // polled three times, stored once
    f.hub.Receive(f.sa, Request(0, t));
    EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::PAUSED);
  }
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::RETIRE, "a")).has_command_ack());
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::RESUME)).has_command_ack());
  f.hub.Receive(f.sa, Request(0, 1.6));
  EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::OUT_OF_SERVICE);
  EXPECT_EQ(StoredReasons(store, episode, 0),
            (std::vector<std::string>{"paused", "out_of_service"}));
  const std::vector<StoredDecision> rows = store.ListDecisions(episode);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].step, 0) << "no decision round made it";
  EXPECT_EQ(rows[0].stamp_s, 1.0);
  EXPECT_EQ(rows[1].stamp_s, 1.6);
  // b is decided for alone (a is out of service): a stored decision with its target.
  f.hub.Receive(f.sb, Request(1, 1.7));
  EXPECT_TRUE(f.b->Take().goal().has_target());
  // Stopped: one row for every robot, written before the episode's end (a stored episode
  // takes no more rows); their later requests add nothing.
  ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::STOP)).has_command_ack());
  f.hub.Receive(f.sb, Request(1, 1.8));
  EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::STOPPED);
  f.hub.Receive(f.sa, Request(0, 1.8));
  EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::STOPPED);
  f.hub.Receive(f.sa, Request(0, 1.9));
  EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::STOPPED);
  EXPECT_EQ(StoredReasons(store, episode, 0),
            (std::vector<std::string>{"paused", "out_of_service", "stopped"}));
  EXPECT_EQ(StoredReasons(store, episode, 1), (std::vector<std::string>{"stopped"}));
  EXPECT_EQ(f.hub.storage_failures(), 0);
}

TEST(OperatorTest, AnEpisodeEndedByAReturnHomeIsStoredAsReturnedHome) {
  TempDb dir;
  RunStore store(dir.file());
  const RunId run = store.CreateRun({"nearest", "test", "{}", ""});
  std::optional<EpisodeId> episode;
  {
    Fleet f(Config(), &store, run);
    episode = store.GetRun(run)->episodes.at(0).id;
    // Both are at their start poses: home at once.
    ASSERT_TRUE(f.Do(Command(wire::OperatorCommand::RETURN_HOME)).has_command_ack());
    f.hub.Receive(f.sa, Request(0, 1.0));
    f.hub.Receive(f.sb, Request(1, 1.0));
    EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::RETURNED_HOME);
    EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::RETURNED_HOME);
    wire::ClientMessage bye;
    bye.mutable_bye()->set_reason("home");
    f.hub.Receive(f.sa, bye);
    f.hub.Receive(f.sb, bye);
  }
  EXPECT_EQ(store.GetEpisode(*episode)->status, EpisodeStatus::kReturnedHome);
  EXPECT_EQ(StoredReasons(store, *episode, 0), (std::vector<std::string>{"returned_home"}));
}

TEST(OperatorTest, AFleetsReportOfTheServersReasonIsStoredAsThatReason) {
  const auto stored_as = [](wire::EpisodeReport::End end) {
    TempDb dir;
    RunStore store(dir.file());
    const RunId run = store.CreateRun({"nearest", "test", "{}", ""});
    std::optional<EpisodeId> episode;
    {
      Fleet f(Config(), &store, run);
      episode = store.GetRun(run)->episodes.at(0).id;
      wire::ClientMessage report;
      report.mutable_report()->set_robot_id(0);
      report.mutable_report()->set_end(end);
      f.hub.Receive(f.sa, report);
      EXPECT_TRUE(f.a->sent.empty()) << "accepted";
      wire::ClientMessage bye;
      bye.mutable_bye()->set_reason("done");
      f.hub.Receive(f.sa, bye);
      f.hub.Receive(f.sb, bye);
    }
    return store.GetEpisode(*episode)->status;
  };
  EXPECT_EQ(stored_as(wire::EpisodeReport::STOPPED), EpisodeStatus::kStopped);
  EXPECT_EQ(stored_as(wire::EpisodeReport::RETURNED_HOME), EpisodeStatus::kReturnedHome);
  EXPECT_EQ(stored_as(wire::EpisodeReport::DONE), EpisodeStatus::kSuccess);
  EXPECT_EQ(stored_as(wire::EpisodeReport::STALLED), EpisodeStatus::kStalled);
}

TEST(OperatorTest, ReturnHomeAtTheEndSendsTheRobotsHomeWhenExplorationIsDone) {
  TempDb dir;
  RunStore store(dir.file());
  const RunId run = store.CreateRun({"nearest", "test", "{}", ""});
  HubConfig config = Config();
  config.return_home = true;
  config.target_coverage = 1e-6;  // done at the first round
  std::optional<EpisodeId> episode;
  {
    Fleet f(config, &store, run);
    episode = store.GetRun(run)->episodes.at(0).id;
    // a has moved away from its start pose; b is still at its own.
    f.hub.Receive(f.sa, Observation(0, 0.5, {2.0, 1.0, 0.0}));
    f.hub.Receive(f.sa, Request(0, 1.0));
    f.hub.Receive(f.sb, Request(1, 1.0));
    const auto events = f.op->TakeEvents();
    EXPECT_NE(std::find(events.begin(), events.end(), wire::FleetEvent::RETURNING_HOME),
              events.end());
    const wire::ServerMessage home = f.a->Take();
    ASSERT_TRUE(home.goal().has_target()) << "its start pose, not done: " << home.DebugString();
    EXPECT_EQ(home.goal().target().x(), 0.0);
    EXPECT_EQ(home.goal().target().y(), 0.0);
    EXPECT_EQ(home.goal().step(), 1u);
    EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::RETURNED_HOME);
    f.hub.Receive(f.sa, Observation(0, 2.0, {0.1, 0.0, 0.0}));
    f.hub.Receive(f.sa, Outcome(0, GoalStatus::kReached, 2.0));
    f.hub.Receive(f.sa, Request(0, 2.1));
    EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::RETURNED_HOME);
    wire::ClientMessage bye;
    bye.mutable_bye()->set_reason("home");
    f.hub.Receive(f.sa, bye);
    f.hub.Receive(f.sb, bye);
  }
  EXPECT_EQ(store.GetEpisode(*episode)->status, EpisodeStatus::kSuccess)
      << "stored as what ended exploration: the target coverage";
  const std::vector<StoredDecision> rows = store.ListDecisions(*episode);
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows.front().robot_index, 0);
  ASSERT_TRUE(rows.front().target) << "the home goal is a stored decision";
  EXPECT_EQ(rows.front().target->x, 0.0);
  for (const StoredDecision& d : rows) {
    EXPECT_NE(d.no_target, NoTargetReason::kDone) << "the round's done answers were not sent";
  }
}

TEST(OperatorTest, WithoutReturnHomeATargetCoverageEndsInDone) {
  HubConfig config = Config();
  config.target_coverage = 1e-6;
  Fleet f(config);
  f.hub.Receive(f.sa, Request(0, 1.0));
  f.hub.Receive(f.sb, Request(1, 1.0));
  EXPECT_EQ(f.a->Take().goal().no_target_reason(), wire::Goal::DONE);
  EXPECT_EQ(f.b->Take().goal().no_target_reason(), wire::Goal::DONE);
}

// Robots that join, leave and come back (issue 12), against the same fake sessions.

TEST(MembershipTest, ADisconnectedRobotKeepsItsPlaceAndTakesItBackWithItsName) {
  Fleet f;
  f.hub.Receive(f.sa, Request(0, 1.0));
  f.hub.Receive(f.sb, Request(1, 1.0));
  EXPECT_EQ(f.a->Take().goal().step(), 1u);
  EXPECT_EQ(f.b->Take().goal().step(), 1u);
  f.op->TakeEvents();
  // a's connection drops without a Bye.
  f.hub.Closed(f.sa);
  EXPECT_EQ(f.op->TakeEvents(), std::vector{wire::FleetEvent::ROBOT_LEFT});
  EXPECT_EQ(f.hub.robot_count(), 2) << "its place is kept";
  wire::ClientMessage status;
  status.mutable_status_request()->set_request_id(1);
  f.hub.Receive(f.so, status);
  EXPECT_EQ(f.op->Take().status().robots(0).state(), wire::RobotStatus::DISCONNECTED);
  // b's round does not wait for it.
  f.hub.Receive(f.sb, Outcome(1, GoalStatus::kReached, 1.5));
  f.hub.Receive(f.sb, Request(1, 2.0));
  EXPECT_EQ(f.b->Take().goal().step(), 2u);
  f.op->TakeEvents();
  // Back with the same name: the same id in the same episode.
  auto a2 = std::make_shared<FakeSink>();
  const SessionId sa2 = f.hub.Open(a2);
  f.hub.Receive(sa2, Hello("a", {0.0, 0.0, 0.0}));
  const wire::ServerMessage welcome = a2->Take();
  ASSERT_TRUE(welcome.has_welcome()) << welcome.DebugString();
  EXPECT_EQ(welcome.welcome().robot_id(), 0u);
  const auto events = f.op->sent;
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().event().kind(), wire::FleetEvent::ROBOT_JOINED);
  EXPECT_NE(events.back().event().detail().find("reconnected"), std::string::npos);
  f.op->TakeEvents();
  // In every round again: the next one waits for it, and its step goes on from its first goal.
  f.hub.Receive(f.sb, Outcome(1, GoalStatus::kReached, 2.5));
  f.hub.Receive(f.sb, Request(1, 3.0));
  EXPECT_TRUE(f.b->sent.empty()) << "the round waits for a, back";
  f.hub.Receive(sa2, Observation(0, 3.0, {0.0, 0.0, 0.0}));
  f.hub.Receive(sa2, Request(0, 3.0));
  EXPECT_EQ(a2->Take().goal().step(), 2u);
  EXPECT_EQ(f.b->Take().goal().step(), 3u);
  // A second session with a connected robot's name is still refused.
  auto twin = std::make_shared<FakeSink>();
  f.hub.Receive(f.hub.Open(twin), Hello("a"));
  EXPECT_EQ(twin->Take().error().code(), Error::ALREADY_REGISTERED);
}

TEST(MembershipTest, ADisconnectedRobotNotBackWithinTheSilenceTimeoutIsDropped) {
  auto now = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
  HubConfig config = Config();
  config.silence_timeout_s = 5.0;
  DecisionHub hub(config, nullptr, std::nullopt, [&] { return now; });
  auto a = std::make_shared<FakeSink>();
  auto b = std::make_shared<FakeSink>();
  auto op = std::make_shared<FakeSink>();
  const SessionId sa = hub.Open(a), sb = hub.Open(b), so = hub.Open(op);
  hub.Receive(so, OperatorHello());
  hub.Receive(sa, Hello("a", {0.0, 0.0, 0.0}));
  hub.Receive(sb, Hello("b", {1.0, 0.0, 0.0}));
  op->TakeEvents();
  hub.Closed(sa);
  now += std::chrono::seconds(4);
  hub.Receive(sb, Observation(1, 4.0, {1.0, 0.0, 0.0}));  // b is not silent
  hub.CheckTimeouts();
  EXPECT_EQ(hub.robot_count(), 2) << "within the timeout";
  now += std::chrono::seconds(2);
  hub.Receive(sb, Observation(1, 6.0, {1.0, 0.0, 0.0}));
  hub.CheckTimeouts();
  EXPECT_EQ(hub.robot_count(), 1);
  const auto events = op->TakeEvents();
  EXPECT_EQ(events.back(), wire::FleetEvent::ROBOT_DROPPED);
  // Too late: with its name it joins as a new robot.
  auto late = std::make_shared<FakeSink>();
  hub.Receive(hub.Open(late), Hello("a"));
  EXPECT_EQ(late->Take().welcome().robot_id(), 2u);
}

TEST(MembershipTest, ARobotThatJoinsARunningEpisodeGetsACellAndGoalsFromTheNextRound) {
  HubConfig config = Config();
  config.strategy = "voronoi";  // decides in each robot's (geodesic) cell
  Fleet f(config);
  f.hub.Receive(f.sa, Request(0, 1.0));
  f.hub.Receive(f.sb, Request(1, 1.0));
  ASSERT_TRUE(f.a->Take().goal().has_target());
  ASSERT_TRUE(f.b->Take().goal().has_target());
  auto c = std::make_shared<FakeSink>();
  const SessionId sc = f.hub.Open(c);
  f.hub.Receive(sc, Hello("c", {0.0, 1.0, 0.0}));
  EXPECT_EQ(c->Take().welcome().robot_id(), 2u);
  f.hub.Receive(sc, Observation(2, 1.5, {0.0, 1.0, 0.0}));
  f.hub.Receive(f.sa, Outcome(0, GoalStatus::kReached, 2.0));
  f.hub.Receive(f.sb, Outcome(1, GoalStatus::kReached, 2.0));
  f.hub.Receive(f.sa, Request(0, 2.0));
  f.hub.Receive(f.sb, Request(1, 2.0));
  EXPECT_TRUE(f.a->sent.empty()) << "the next round waits for the newcomer too";
  f.hub.Receive(sc, Request(2, 2.0));
  const wire::ServerMessage gc = c->Take();
  ASSERT_TRUE(gc.has_goal());
  EXPECT_TRUE(gc.goal().has_target()) << gc.DebugString();
  EXPECT_EQ(gc.goal().cell_kind(), wire::Goal::GEODESIC);
  EXPECT_EQ(gc.goal().step(), 1u);
  EXPECT_EQ(f.a->Take().goal().step(), 2u);
}

}  // namespace
}  // namespace vorex
