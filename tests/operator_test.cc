// The operator API (issue 12, protocol version 2) against a real vorexd: a daemon process on
// loopback (port 0, its own temporary directory and database), robots and operators over TCP,
// and `vorex ctl` and `vorex fleet` as processes. Covers: each operator command with its answer,
// its effect on the robots' goals and its event; a version-1 robot served unchanged beside a
// version-2 operator; the operator token; `vorex ctl` against a running simulated fleet.

#include <gtest/gtest.h>

#include <deque>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "client/robot_client.h"
#include "client/tcp_link.h"
#include "proto/convert.h"
#include "storage/run_store.h"
#include "tests/daemon_process.h"
#include "tests/open_scan.h"

namespace vorex {
namespace {

using testing::Daemon;
using testing::RunCommand;
using testing::TempDir;

using testing::OpenScan;

wire::HelloInfo HelloFor(const std::string& name, Pose2 start,
                         uint32_t version = wire::kProtocolVersion) {
  wire::HelloInfo hello;
  hello.protocol_version = version;
  hello.robot_name = name;
  hello.start_pose = start;
  hello.map_hint = GridGeometry(0.1, {-10.0, -10.0}, {200, 200});
  hello.episode_seed = 3;
  return hello;
}

std::unique_ptr<RobotClient> Robot(const Daemon& d) {
  return std::make_unique<RobotClient>(MakeTcpLink("127.0.0.1", d.port()),
                                       std::chrono::seconds(20));
}

// An operator's connection, as a tool other than `vorex ctl` would speak it.
class Operator {
 public:
  Operator(const Daemon& d, bool watch, const std::string& token = "")
      : link_(MakeTcpLink("127.0.0.1", d.port())) {
    wire::ClientMessage hello;
    hello.mutable_operator_hello()->set_protocol_version(wire::kProtocolVersion);
    hello.mutable_operator_hello()->set_operator_token(token);
    hello.mutable_operator_hello()->set_client_name("operator_test");
    hello.mutable_operator_hello()->set_watch(watch);
    link_->Send(hello);
    first_ = Next();
  }
  const wire::ServerMessage& first() const { return first_; }
  wire::ServerMessage Next() {
    std::optional<wire::ServerMessage> m = link_->Receive(std::chrono::seconds(20));
    if (!m) throw std::runtime_error("no message from the server within 20 s");
    return *m;
  }
  // The next message that is not an event (events are kept for NextEvent).
  wire::ServerMessage NextAnswer() {
    for (;;) {
      wire::ServerMessage m = Next();
      if (!m.has_event()) return m;
      events_.push_back(m.event());
    }
  }
  // The next event, skipping COVERAGE events unless asked for.
  wire::FleetEvent NextEvent(bool coverage = false) {
    for (;;) {
      wire::FleetEvent event;
      if (!events_.empty()) {
        event = events_.front();
        events_.pop_front();
      } else {
        const wire::ServerMessage m = Next();
        if (!m.has_event()) throw std::runtime_error("expected an event: " + m.DebugString());
        event = m.event();
      }
      if (coverage || event.kind() != wire::FleetEvent::COVERAGE) return event;
    }
  }
  // Sends the command and returns its answer (a CommandAck or an Error).
  wire::ServerMessage Do(wire::OperatorCommand::Action action, const std::string& robot = "",
                         double coverage = 0.0) {
    wire::ClientMessage m;
    m.mutable_command()->set_request_id(++request_);
    m.mutable_command()->set_action(action);
    m.mutable_command()->set_robot(robot);
    m.mutable_command()->set_target_coverage(coverage);
    link_->Send(m);
    const wire::ServerMessage answer = NextAnswer();
    EXPECT_EQ(
        answer.has_command_ack() ? answer.command_ack().request_id() : answer.error().request_id(),
        request_);
    return answer;
  }
  wire::FleetStatus Status() {
    wire::ClientMessage m;
    m.mutable_status_request()->set_request_id(++request_);
    link_->Send(m);
    const wire::ServerMessage answer = NextAnswer();
    if (!answer.has_status())
      throw std::runtime_error("expected a status: " + answer.DebugString());
    return answer.status();
  }

 private:
  std::unique_ptr<RobotLink> link_;
  wire::ServerMessage first_;
  std::deque<wire::FleetEvent> events_;
  uint64_t request_ = 0;
};

// Each robot sends a scan from "pose" and asks; both goals are returned (sync round).
std::pair<wire::GoalInfo, wire::GoalInfo> Round(RobotClient& a, RobotClient& b, double stamp,
                                                Pose2 pa, Pose2 pb) {
  a.Observe(stamp, pa, OpenScan());
  b.Observe(stamp, pb, OpenScan());
  a.SendGoalRequest(stamp);
  b.SendGoalRequest(stamp);
  return {a.AwaitGoal(), b.AwaitGoal()};
}

TEST(OperatorProcessTest, EachCommandOverTcpWithItsEventAndItsEffect) {
  TempDir dir("operator-commands");
  std::optional<EpisodeId> episode;
  {
    Daemon d(dir.path(), {"--strategy", "nearest"});
    Operator watcher(d, /*watch=*/true);
    ASSERT_TRUE(watcher.first().has_operator_welcome()) << watcher.first().DebugString();
    Operator op(d, /*watch=*/false);
    ASSERT_TRUE(op.first().has_operator_welcome());
    EXPECT_EQ(op.first().operator_welcome().protocol_version(), 2u);

    auto a = Robot(d);
    auto b = Robot(d);
    a->Hello(HelloFor("alpha", {0.0, 0.0, 0.0}));
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::EPISODE_STARTED);
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::ROBOT_JOINED);
    b->Hello(HelloFor("bravo", {1.0, 0.0, 0.0}));
    const wire::FleetEvent joined = watcher.NextEvent();
    EXPECT_EQ(joined.kind(), wire::FleetEvent::ROBOT_JOINED);
    EXPECT_EQ(joined.robot_name(), "bravo");

    // A decision round: a goal each, then the round's coverage.
    auto [ga, gb] = Round(*a, *b, 1.0, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0});
    ASSERT_TRUE(ga.target);
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::GOAL_GIVEN);
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::GOAL_GIVEN);
    const wire::FleetEvent coverage = watcher.NextEvent(/*coverage=*/true);
    EXPECT_EQ(coverage.kind(), wire::FleetEvent::COVERAGE);
    EXPECT_GT(coverage.known_share(), 0.0);
    a->ReportOutcome(GoalStatus::kReached, 1.5);
    const wire::FleetEvent ended = watcher.NextEvent();
    EXPECT_EQ(ended.kind(), wire::FleetEvent::GOAL_ENDED);
    EXPECT_EQ(ended.outcome(), wire::GoalOutcome::REACHED);
    b->ReportOutcome(GoalStatus::kReached, 1.5);
    watcher.NextEvent();

    // Status: both robots, with their poses.
    const wire::FleetStatus status = op.Status();
    EXPECT_EQ(status.state(), wire::FleetStatus::RUNNING);
    ASSERT_EQ(status.robots_size(), 2);
    EXPECT_EQ(status.robots(1).name(), "bravo");
    EXPECT_EQ(status.robots(1).pose().x(), 1.0);
    EXPECT_EQ(status.operators(), 2u);

    // Pause: no goals, reason paused; resume: the round goes on.
    ASSERT_TRUE(op.Do(wire::OperatorCommand::PAUSE).has_command_ack());
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::PAUSED);
    a->SendGoalRequest(2.0);
    const wire::GoalInfo paused = a->AwaitGoal();
    EXPECT_FALSE(paused.target);
    EXPECT_EQ(paused.no_target, NoTargetReason::kPaused);
    EXPECT_EQ(watcher.NextEvent().no_target_reason(), wire::Goal::PAUSED);
    EXPECT_EQ(op.Status().state(), wire::FleetStatus::PAUSED);
    ASSERT_TRUE(op.Do(wire::OperatorCommand::RESUME).has_command_ack());
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::RESUMED);
    std::tie(ga, gb) = Round(*a, *b, 2.0, {0.5, 0.0, 0.0}, {1.0, 0.5, 0.0});
    EXPECT_EQ(ga.step, 2) << "the round after the pause is the robot's second decided goal";
    watcher.NextEvent();
    watcher.NextEvent();
    a->ReportOutcome(GoalStatus::kReached, 2.5);
    b->ReportOutcome(GoalStatus::kReached, 2.5);
    watcher.NextEvent();
    watcher.NextEvent();

    // Retire bravo: out of service, and alpha's round no longer waits for it.
    ASSERT_TRUE(op.Do(wire::OperatorCommand::RETIRE, "bravo").has_command_ack());
    const wire::FleetEvent retired = watcher.NextEvent();
    EXPECT_EQ(retired.kind(), wire::FleetEvent::ROBOT_RETIRED);
    EXPECT_EQ(retired.robot_id(), 1u);
    b->SendGoalRequest(3.0);
    EXPECT_EQ(b->AwaitGoal().no_target, NoTargetReason::kOutOfService);
    watcher.NextEvent();
    a->Observe(3.0, {0.5, 0.5, 0.0}, OpenScan());
    a->SendGoalRequest(3.0);
    EXPECT_EQ(a->AwaitGoal().step, 3) << "decided without bravo";
    watcher.NextEvent();
    a->ReportOutcome(GoalStatus::kReached, 3.5);
    watcher.NextEvent();
    ASSERT_TRUE(op.Do(wire::OperatorCommand::RESTORE, "bravo").has_command_ack());
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::ROBOT_RESTORED);

    // Bad input: one error naming it, the operator's connection kept.
    const wire::ServerMessage unknown = op.Do(wire::OperatorCommand::RETIRE, "charlie");
    ASSERT_TRUE(unknown.has_error());
    EXPECT_EQ(unknown.error().code(), wire::Error::BAD_COMMAND);
    EXPECT_NE(unknown.error().message().find("\"charlie\""), std::string::npos);
    const wire::ServerMessage bad = op.Do(wire::OperatorCommand::SET_TARGET_COVERAGE, "", 2.0);
    ASSERT_TRUE(bad.has_error());
    EXPECT_NE(bad.error().message().find("command.target_coverage"), std::string::npos);
    ASSERT_TRUE(op.Do(wire::OperatorCommand::SET_TARGET_COVERAGE, "", 0.95).has_command_ack());
    const wire::FleetEvent target = watcher.NextEvent();
    EXPECT_EQ(target.kind(), wire::FleetEvent::TARGET_COVERAGE_SET);
    EXPECT_DOUBLE_EQ(target.known_share(), 0.95);
    EXPECT_DOUBLE_EQ(op.Status().target_coverage(), 0.95);

    // Home: the start pose as the goal, then returned home.
    ASSERT_TRUE(op.Do(wire::OperatorCommand::RETURN_HOME).has_command_ack());
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::RETURNING_HOME);
    a->Observe(4.0, {2.0, 1.0, 0.0}, OpenScan());
    a->SendGoalRequest(4.0);
    const wire::GoalInfo home = a->AwaitGoal();
    ASSERT_TRUE(home.target);
    EXPECT_EQ(home.target->x, 0.0);
    EXPECT_EQ(home.target->y, 0.0);
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::GOAL_GIVEN);
    a->Observe(5.0, {0.1, 0.0, 0.0}, OpenScan());
    a->ReportOutcome(GoalStatus::kReached, 5.0);
    watcher.NextEvent();
    a->SendGoalRequest(5.1);
    EXPECT_EQ(a->AwaitGoal().no_target, NoTargetReason::kReturnedHome);
    EXPECT_EQ(watcher.NextEvent().no_target_reason(), wire::Goal::RETURNED_HOME);

    // Stop: the robots are told, the episode is stored as stopped.
    ASSERT_TRUE(op.Do(wire::OperatorCommand::STOP).has_command_ack());
    EXPECT_EQ(watcher.NextEvent().kind(), wire::FleetEvent::STOPPED);
    const wire::FleetEvent end = watcher.NextEvent();
    EXPECT_EQ(end.kind(), wire::FleetEvent::EPISODE_ENDED);
    EXPECT_EQ(end.end_reason(), "stopped");
    b->SendGoalRequest(6.0);
    EXPECT_EQ(b->AwaitGoal().no_target, NoTargetReason::kStopped);
    a->Bye("stopped");
    b->Bye("stopped");
    episode = EpisodeId{static_cast<int64_t>(end.episode_id())};
    EXPECT_EQ(d.Stop(), 0);
  }
  RunStore store(dir.path() / "vorex.db", RunStoreOptions{.read_only = true});
  const std::optional<StoredEpisode> stored = store.GetEpisode(*episode);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->status, EpisodeStatus::kStopped);
  // The home goal is a stored decision like the strategy's: alpha's steps 1 to 4. The
  // operator's answers without target are stored too, step 0, once per change of reason.
  int alpha = 0;
  std::vector<std::string> reasons[2];
  for (const StoredDecision& decision : store.ListDecisions(*episode)) {
    if (decision.step > 0) alpha += decision.robot_index == 0 ? 1 : 0;
    if (decision.step == 0) {
      ASSERT_FALSE(decision.target);
      reasons[decision.robot_index].emplace_back(ToString(decision.no_target));
    }
  }
  EXPECT_EQ(alpha, 4);
  EXPECT_EQ(reasons[0], (std::vector<std::string>{"paused", "returned_home", "stopped"}));
  EXPECT_EQ(reasons[1], (std::vector<std::string>{"out_of_service", "stopped"}));
}

// What a robot is answered over a scripted episode, as serialized Goals.
std::vector<std::string> ScriptedGoals(const std::filesystem::path& dir, uint32_t version,
                                       bool with_operator) {
  Daemon d(dir, {"--strategy", "nearest"});
  std::optional<Operator> watcher, asker;
  if (with_operator) {
    watcher.emplace(d, /*watch=*/true);
    EXPECT_TRUE(watcher->first().has_operator_welcome());
    asker.emplace(d, /*watch=*/false);
  }
  auto link = MakeTcpLink("127.0.0.1", d.port());
  wire::ClientMessage hello;
  *hello.mutable_hello() = wire::ToWire(HelloFor("old", {0.0, 0.0, 0.0}, version));
  link->Send(hello);
  const std::optional<wire::ServerMessage> welcome = link->Receive(std::chrono::seconds(20));
  EXPECT_TRUE(welcome && welcome->has_welcome());
  if (welcome) {
    EXPECT_EQ(welcome->welcome().protocol_version(), version);
  }
  std::vector<std::string> goals;
  Pose2 pose{0.0, 0.0, 0.0};
  for (int k = 1; k <= 4; ++k) {
    wire::ClientMessage obs;
    *obs.mutable_observation() =
        wire::ToWire(wire::ObservationInfo{RobotId(0), k * 1.0, pose, OpenScan()});
    link->Send(obs);
    wire::ClientMessage request;
    *request.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{RobotId(0), k * 1.0});
    link->Send(request);
    const std::optional<wire::ServerMessage> goal = link->Receive(std::chrono::seconds(20));
    EXPECT_TRUE(goal && goal->has_goal());
    if (!goal || !goal->has_goal()) break;
    goals.push_back(goal->SerializeAsString());
    if (goal->goal().has_target())
      pose = {goal->goal().target().x(), goal->goal().target().y(), 0.0};
    wire::ClientMessage outcome;
    *outcome.mutable_goal_outcome() =
        wire::ToWire(wire::OutcomeInfo{RobotId(0), GoalStatus::kReached, k + 0.5});
    link->Send(outcome);
    if (asker) {
      EXPECT_EQ(asker->Status().robots_size(), 1);  // an operator asking between the goals
    }
  }
  if (watcher) {
    // The watcher saw the robot's goals.
    int given = 0;
    for (int n = 0; n < 3 + 2 * 4 && given < 4; ++n) {
      given += watcher->NextEvent().kind() == wire::FleetEvent::GOAL_GIVEN ? 1 : 0;
    }
    EXPECT_EQ(given, 4);
  }
  return goals;
}

TEST(OperatorProcessTest, AVersionOneRobotIsServedUnchangedBesideAVersionTwoOperator) {
  TempDir dir("operator-v1");
  std::filesystem::create_directories(dir.path() / "alone");
  std::filesystem::create_directories(dir.path() / "operated");
  const std::vector<std::string> alone = ScriptedGoals(dir.path() / "alone", 1, false);
  const std::vector<std::string> operated = ScriptedGoals(dir.path() / "operated", 1, true);
  ASSERT_EQ(alone.size(), 4u);
  EXPECT_EQ(alone, operated) << "the same Goals, byte for byte, with an operator watching";
}

std::string Ctl(const Daemon& d, const std::string& args) {
  return std::string(VOREX_CLI) + " ctl --server " + d.url() + " " + args + " 2>&1";
}

TEST(OperatorProcessTest, AWrongOperatorTokenIsRefusedAndTheFleetTokenIsNoOperatorToken) {
  TempDir dir("operator-token");
  // Three refusals in a row would start the authentication back-off (proto/README.md, Limits),
  // which would refuse the right token too: this test makes three, so it allows more.
  const std::filesystem::path config = dir.path() / "vorexd.yaml";
  std::ofstream(config) << "limits:\n  auth_failures_before_backoff: 10\n";
  Daemon d(dir.path(),
           {"--config", config.string(), "--token", "fleet", "--operator-token", "boss"});
  {
    Operator wrong(d, false, "fleet");
    ASSERT_TRUE(wrong.first().has_error());
    EXPECT_EQ(wrong.first().error().code(), wire::Error::BAD_TOKEN);
  }
  const auto [refused, refused_code] = RunCommand(Ctl(d, "--token guess status"));
  EXPECT_EQ(refused_code, 1) << refused;
  EXPECT_NE(refused.find("refused the operator token"), std::string::npos) << refused;
  const auto [missing, missing_code] = RunCommand(Ctl(d, "status"));
  EXPECT_EQ(missing_code, 1) << missing;
  EXPECT_NE(missing.find("operator_token: missing"), std::string::npos) << missing;
  const auto [ok, ok_code] = RunCommand(Ctl(d, "--token boss status --json"));
  EXPECT_EQ(ok_code, 0) << ok;
  EXPECT_EQ(nlohmann::json::parse(ok)["state"], "NO_EPISODE");
}

TEST(OperatorProcessTest, CtlAnswersClearlyForAnUnreachableServerAndBadInput) {
  TempDir dir("operator-unreachable");
  uint16_t port = 0;
  {
    Daemon d(dir.path());
    port = d.port();
    const auto [none, none_code] = RunCommand(Ctl(d, "pause"));
    EXPECT_EQ(none_code, 1) << none;
    EXPECT_NE(none.find("no episode is open"), std::string::npos) << none;
    const auto [bad, bad_code] = RunCommand(Ctl(d, "target 1.5"));
    EXPECT_EQ(bad_code, 1) << bad;
    EXPECT_NE(bad.find("command.target_coverage"), std::string::npos) << bad;
    EXPECT_EQ(d.Stop(), 0);
  }
  const auto [out, code] =
      RunCommand(std::string(VOREX_CLI) + " ctl --server tcp://127.0.0.1:" + std::to_string(port) +
                 " status 2>&1");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("cannot reach the server"), std::string::npos) << out;
  const auto [usage, usage_code] =
      RunCommand(std::string(VOREX_CLI) + " ctl --server dds://0 status 2>&1");
  EXPECT_EQ(usage_code, 2) << usage;
  const auto [help, help_code] = RunCommand(std::string(VOREX_CLI) + " ctl --help");
  EXPECT_EQ(help_code, 0);
  EXPECT_NE(help.find("retire"), std::string::npos) << help;
}

// `vorex ctl` as a process against `vorex fleet` as a process: watch, pause (the fleet waits),
// status, resume (the episode reaches its target), and the events of it all. The first pause
// comes from an operator connection that pauses as soon as the episode starts, so that the
// episode is paused whatever the machine's speed.
TEST(OperatorProcessTest, CtlPausesAndResumesARunningSimulatedFleet) {
  TempDir dir("operator-ctl");
  Daemon d(dir.path(), {"--strategy", "nearest"});
  Operator pauser(d, /*watch=*/true);
  ASSERT_TRUE(pauser.first().has_operator_welcome());
  // The watch, as a process of its own, connected before the fleet.
  std::string watch_out;
  // It watches until the daemon stops (below), so that it sees every event of the episode
  // whatever the machine's load makes of their order.
  std::thread watch([&] { watch_out = RunCommand(Ctl(d, "watch --json")).first; });
  for (int tries = 0; tries < 500; ++tries) {
    const auto [out, code] = RunCommand(Ctl(d, "status --json"));
    ASSERT_EQ(code, 0) << out;
    // The watch, the pauser and this status request.
    if (nlohmann::json::parse(out)["operators"].get<int>() >= 3) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::string fleet_out;
  int fleet_code = -1;
  std::thread fleet([&] {
    std::tie(fleet_out, fleet_code) =
        RunCommand(std::string(VOREX_CLI) + " fleet --server " + d.url() +
                   " --world hall --robots 2 --seed 7 --json 2>/dev/null");
  });
  // However the test ends: resume (a paused fleet would wait forever), then collect both.
  struct Finally {
    std::function<void()> run;
    ~Finally() { run(); }
  } finally{[&] {
    if (fleet.joinable()) {
      RunCommand(Ctl(d, "resume"));
      fleet.join();
    }
    if (watch.joinable()) {
      d.Stop();
      watch.join();
    }
  }};
  EXPECT_EQ(pauser.NextEvent().kind(), wire::FleetEvent::EPISODE_STARTED);
  ASSERT_TRUE(pauser.Do(wire::OperatorCommand::PAUSE).has_command_ack());

  // While paused no round is decided.
  const auto status_now = [&] {
    const auto [out, code] = RunCommand(Ctl(d, "status --json"));
    EXPECT_EQ(code, 0) << out;
    return nlohmann::json::parse(out);
  };
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const nlohmann::json paused = status_now();
  EXPECT_EQ(paused["state"], "PAUSED") << paused.dump();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  EXPECT_EQ(status_now()["rounds"], paused["rounds"]) << "a paused episode decides nothing";
  const auto [again, again_code] = RunCommand(Ctl(d, "pause"));
  EXPECT_EQ(again_code, 0) << again;
  EXPECT_NE(again.find("paused already"), std::string::npos) << again;
  const auto [human, human_code] = RunCommand(Ctl(d, "status"));
  EXPECT_EQ(human_code, 0);
  EXPECT_NE(human.find("paused"), std::string::npos) << human;
  const auto [resumed, resumed_code] = RunCommand(Ctl(d, "resume --json"));
  ASSERT_EQ(resumed_code, 0) << resumed;
  EXPECT_NE(nlohmann::json::parse(resumed)["message"].get<std::string>().find("resumed"),
            std::string::npos)
      << resumed;
  fleet.join();
  EXPECT_EQ(d.Stop(), 0);
  watch.join();
  ASSERT_EQ(fleet_code, 0) << fleet_out;
  const nlohmann::json result = nlohmann::json::parse(fleet_out.substr(0, fleet_out.find('\n')));
  EXPECT_TRUE(result["success"].get<bool>()) << "resumed, the episode reached its target";
  // The watch saw the episode begin, pause and resume: one JSON event per line.
  std::istringstream lines(watch_out);
  std::string line;
  std::vector<std::string> kinds;
  while (std::getline(lines, line)) {
    if (!line.empty() && line[0] == '{') kinds.push_back(nlohmann::json::parse(line)["kind"]);
  }
  ASSERT_GE(kinds.size(), 6u) << watch_out;
  EXPECT_EQ(kinds[0], "EPISODE_STARTED") << watch_out;
  EXPECT_NE(std::find(kinds.begin(), kinds.end(), "ROBOT_JOINED"), kinds.end()) << watch_out;
  const auto paused_at = std::find(kinds.begin(), kinds.end(), "PAUSED");
  ASSERT_NE(paused_at, kinds.end()) << watch_out;
  EXPECT_NE(std::find(paused_at, kinds.end(), "RESUMED"), kinds.end()) << watch_out;
}

// A simulated fleet that an operator stops ends its episode as "stopped" (the server's reason,
// not no_frontier), and the episode is stored as stopped with the fleet's own totals.
TEST(OperatorProcessTest, AStoppedSimulatedFleetReportsTheServersReason) {
  TempDir dir("operator-stop-fleet");
  std::optional<EpisodeId> episode;
  std::string fleet_out;
  int fleet_code = -1;
  {
    Daemon d(dir.path(), {"--strategy", "nearest"});
    Operator op(d, /*watch=*/true);
    ASSERT_TRUE(op.first().has_operator_welcome());
    std::thread fleet([&] {
      std::tie(fleet_out, fleet_code) =
          RunCommand(std::string(VOREX_CLI) + " fleet --server " + d.url() +
                     " --world hall --robots 2 --seed 7 --json 2>/dev/null");
    });
    struct Joiner {
      std::thread& t;
      ~Joiner() {
        if (t.joinable()) t.join();
      }
    } joiner{fleet};
    // Stopped after its first decision round, whatever the machine's speed.
    const wire::FleetEvent started = op.NextEvent();
    ASSERT_EQ(started.kind(), wire::FleetEvent::EPISODE_STARTED);
    while (op.NextEvent(/*coverage=*/true).kind() != wire::FleetEvent::COVERAGE) {
    }
    ASSERT_TRUE(op.Do(wire::OperatorCommand::STOP).has_command_ack());
    fleet.join();
    EXPECT_EQ(d.Stop(), 0);
    wire::FleetEvent event = op.NextEvent();
    while (event.kind() != wire::FleetEvent::EPISODE_ENDED) event = op.NextEvent();
    EXPECT_EQ(event.end_reason(), "stopped");
    episode = EpisodeId{static_cast<int64_t>(event.episode_id())};
  }
  ASSERT_EQ(fleet_code, 0) << fleet_out;
  const nlohmann::json result = nlohmann::json::parse(fleet_out.substr(0, fleet_out.find('\n')));
  EXPECT_EQ(result["end"], "stopped") << fleet_out;
  EXPECT_FALSE(result["success"].get<bool>());
  RunStore store(dir.path() / "vorex.db", RunStoreOptions{.read_only = true});
  const std::optional<StoredEpisode> stored = store.GetEpisode(*episode);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->status, EpisodeStatus::kStopped);
  ASSERT_TRUE(stored->true_coverage) << "the fleet's report is stored with the stop";
  EXPECT_DOUBLE_EQ(*stored->true_coverage, result["coverage"].get<double>());
}

// vorexd --return-home: once the server's target coverage is reached, every robot of a
// simulated fleet is sent to its start pose; the fleet ends its episode as returned_home, and
// the episode is stored as what ended exploration (success), every robot's last goal its home.
TEST(OperatorProcessTest, ReturnHomeEndsEveryEpisodeWithTheRobotsAtTheirStartPoses) {
  TempDir dir("operator-return-home");
  std::string fleet_out;
  int fleet_code = -1;
  {
    Daemon d(dir.path(), {"--strategy", "nearest", "--return-home", "--target-coverage", "0.2"});
    // The fleet's own target is never reached: the server ends the episode.
    std::tie(fleet_out, fleet_code) =
        RunCommand(std::string(VOREX_CLI) + " fleet --server " + d.url() +
                   " --world hall --robots 2 --seed 7 --target-coverage 1 --json 2>/dev/null");
    EXPECT_EQ(d.Stop(), 0);
  }
  ASSERT_EQ(fleet_code, 0) << fleet_out;
  const nlohmann::json result = nlohmann::json::parse(fleet_out.substr(0, fleet_out.find('\n')));
  EXPECT_EQ(result["end"], "returned_home") << fleet_out;
  RunStore store(dir.path() / "vorex.db", RunStoreOptions{.read_only = true});
  const EpisodeId episode{static_cast<int64_t>(result["server"]["episode"].get<uint64_t>())};
  const std::optional<StoredEpisode> stored = store.GetEpisode(episode);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->status, EpisodeStatus::kSuccess);
  // Each robot's first decision was made at its start pose; its last goal with a target is
  // that pose, and its last answer says it is home.
  std::map<int, std::vector<StoredDecision>> by_robot;
  for (const StoredDecision& d : store.ListDecisions(episode)) by_robot[d.robot_index].push_back(d);
  ASSERT_EQ(by_robot.size(), 2u);
  for (const auto& [robot, rows] : by_robot) {
    const Pose2 start = rows.front().pose;
    std::optional<Point2> last_target;
    for (const StoredDecision& d : rows) {
      if (d.target) last_target = d.target;
    }
    ASSERT_TRUE(last_target) << "robot " << robot;
    EXPECT_NEAR(last_target->x, start.x, 1e-9) << "robot " << robot;
    EXPECT_NEAR(last_target->y, start.y, 1e-9) << "robot " << robot;
    EXPECT_EQ(rows.back().no_target, NoTargetReason::kReturnedHome) << "robot " << robot;
  }
}

TEST(OperatorProcessTest, OdomRobotsReturnHomeToWhereTheyStartedInTheirOwnFrames) {
  // Robots without start poses report odom poses whose origin is not where they started
  // (--unknown-start offsets it). Home is the first pose each reported: an aligned robot's goal
  // is in map, with the same place in its odom frame beside it; an unaligned one's in odom.
  TempDir dir("operator-odom-home");
  std::string fleet_out;
  int fleet_code = -1;
  {
    // The map of an unknown-start fleet is twice the world's diagonal wide: 4 % of it known is
    // about half the office.
    Daemon d(dir.path(), {"--strategy", "cost", "--return-home", "--target-coverage", "0.04"});
    std::tie(fleet_out, fleet_code) =
        RunCommand(std::string(VOREX_CLI) + " fleet --server " + d.url() +
                   " --world office --robots 3 --seed 3 --unknown-start --start-spread 10 "
                   "--target-coverage 1 --json 2>/dev/null");
    EXPECT_EQ(d.Stop(), 0);
  }
  ASSERT_EQ(fleet_code, 0) << fleet_out;
  const nlohmann::json result = nlohmann::json::parse(fleet_out.substr(0, fleet_out.find('\n')));
  EXPECT_EQ(result["end"], "returned_home") << fleet_out;
  RunStore store(dir.path() / "vorex.db", RunStoreOptions{.read_only = true});
  const EpisodeId episode{static_cast<int64_t>(result["server"]["episode"].get<uint64_t>())};
  std::map<int, std::vector<StoredDecision>> by_robot;
  for (const StoredDecision& d : store.ListDecisions(episode)) by_robot[d.robot_index].push_back(d);
  ASSERT_EQ(by_robot.size(), 3u);
  for (const auto& [robot, rows] : by_robot) {
    EXPECT_EQ(rows.back().no_target, NoTargetReason::kReturnedHome) << "robot " << robot;
  }
}

}  // namespace
}  // namespace vorex
