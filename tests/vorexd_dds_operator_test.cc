// The operator API over DDS (issue 12) against a real vorexd: each command on rt/vorex/command,
// its answer on rt/vorex/command_answer and its event on rt/vorex/events (read reliable, keep
// last 100, transient local: the events written before the daemon's writer had matched this
// reader are delivered too). The robots are served over TCP beside it. Each test has a daemon
// of its own on a DDS domain of its own.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <optional>
#include <string>
#include <thread>

#include "client/robot_client.h"
#include "client/tcp_link.h"
#include "proto/convert.h"
#include "proto/dds/convert.h"
#include "proto/dds/participant.h"
#include "tests/daemon_process.h"
#include "tests/dds_domain.h"
#include "tests/dds_test_support.h"
#include "tests/open_scan.h"

namespace vorex {
namespace {

using testing::Daemon;
using testing::TempDir;

std::string LoopbackConfig() {
  return std::string(std::getenv("VOREX_SOURCE_DIR")) + "/deploy/cyclonedds-loopback.xml";
}

// Waits are long (minutes): they fail only when something never comes, never on a slow machine.
constexpr std::chrono::minutes kWait{2};

// An operator on DDS: a plain participant with the command writer and the answer and event
// readers, as a ROS 2 tool would have.
class DdsOperator {
 public:
  DdsOperator(uint32_t domain, std::string token = "")
      : participant_(domain, "file://" + LoopbackConfig()), token_(std::move(token)) {
    const dds_entity_t p = participant_.handle();
    const dds::QosPtr session = dds::SessionQos();
    dds::QosPtr echo(dds_create_qos());
    dds_qset_reliability(echo.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(echo.get(), DDS_HISTORY_KEEP_LAST, dds::kEventsDepth);
    dds_qset_durability(echo.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
    command_ = dds_create_writer(
        p, dds::MakeTopic(p, vorex_msgs_msg_dds__OperatorCommand__desc, dds::kCommandTopic),
        session.get(), nullptr);
    answer_ = dds_create_reader(
        p, dds::MakeTopic(p, vorex_msgs_msg_dds__CommandAnswer__desc, dds::kCommandAnswerTopic),
        echo.get(), nullptr);
    events_ = dds_create_reader(
        p, dds::MakeTopic(p, vorex_msgs_msg_dds__FleetEvent__desc, dds::kEventsTopic), echo.get(),
        nullptr);
    guid_ = participant_.guid();
  }
  // Whether the daemon's endpoints were matched (waiting minutes at most: only a daemon that
  // never comes fails it).
  bool Connected() {
    const auto matched = [](dds_entity_t endpoint, bool is_writer) {
      const auto deadline = std::chrono::steady_clock::now() + kWait;
      while (dds::MatchedCount(endpoint, is_writer) == 0) {
        if (std::chrono::steady_clock::now() >= deadline) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      return true;
    };
    return matched(command_, true) && matched(answer_, false) && matched(events_, false);
  }
  // Sends the command; its answer (a CommandAck or an Error), or nullopt after kWait.
  std::optional<wire::ServerMessage> Do(wire::OperatorCommand::Action action,
                                        const std::string& robot = "", double coverage = 0.0) {
    wire::OperatorCommand c;
    c.set_request_id(++request_);
    c.set_action(action);
    c.set_robot(robot);
    c.set_target_coverage(coverage);
    const dds::Sample<dds::OperatorCommandMsg> sample = dds::ToDds(c, token_, "dds_test");
    if (dds_write(command_, &sample.msg) != DDS_RETCODE_OK) return std::nullopt;
    const auto deadline = std::chrono::steady_clock::now() + kWait;
    std::optional<wire::ServerMessage> got;
    while (!got && std::chrono::steady_clock::now() < deadline) {
      dds::TakeAll<dds::CommandAnswerMsg>(
          answer_, [&](const dds::CommandAnswerMsg& m, const dds_sample_info_t& info) {
            if (info.valid_data && dds::AddressedTo(m, guid_) && m.request_id == request_) {
              got = dds::FromDds(m);
            }
          });
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return got;
  }
  // The next event of "kind" (the others are skipped), or nullopt after kWait.
  std::optional<wire::FleetEvent> Await(wire::FleetEvent::Kind kind) {
    const auto deadline = std::chrono::steady_clock::now() + kWait;
    while (std::chrono::steady_clock::now() < deadline) {
      dds::TakeAll<dds::FleetEventMsg>(
          events_, [&](const dds::FleetEventMsg& m, const dds_sample_info_t& info) {
            if (info.valid_data) events_seen_.push_back(dds::FromDds(m));
          });
      while (!events_seen_.empty()) {
        wire::FleetEvent e = events_seen_.front();
        events_seen_.pop_front();
        if (e.kind() == kind) return e;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

 private:
  dds::Participant participant_;
  std::string token_;
  dds_entity_t command_ = 0, answer_ = 0, events_ = 0;
  dds::Guid guid_{};
  uint64_t request_ = 0;
  std::deque<wire::FleetEvent> events_seen_;
};

using testing::OpenScan;

// A daemon on a DDS domain of its own, an operator on it, two TCP robots "alpha" (at the
// origin) and "bravo" (1 m ahead) that have each had one goal.
struct DdsOperated {
  explicit DdsOperated(const std::string& tag, std::vector<std::string> extra = {})
      : dir(tag),
        domain(testing::LeaseDdsDomain()),
        daemon(dir.path(), Args(domain, extra)),
        op(domain) {
    EXPECT_TRUE(op.Connected());
    // The daemon's events reach this operator once the episode starts: a robot says hello.
    for (auto [robot, name, x] : {std::tuple{&a, "alpha", 0.0}, {&b, "bravo", 1.0}}) {
      *robot = std::make_unique<RobotClient>(MakeTcpLink("127.0.0.1", daemon.port()), kWait);
      wire::HelloInfo hello;
      hello.robot_name = name;
      hello.start_pose = {x, 0.0, 0.0};
      hello.map_hint = GridGeometry(0.1, {-10.0, -10.0}, {200, 200});
      hello.episode_seed = 3;
      (*robot)->Hello(hello);
    }
    a->Observe(1.0, {0.0, 0.0, 0.0}, OpenScan());
    b->Observe(1.0, {1.0, 0.0, 0.0}, OpenScan());
    a->SendGoalRequest(1.0);
    b->SendGoalRequest(1.0);
    first_a = a->AwaitGoal();
    first_b = b->AwaitGoal();
  }
  static std::vector<std::string> Args(uint32_t domain, std::vector<std::string> extra) {
    std::vector<std::string> args = {"--strategy",           "nearest",      "--dds-domain",
                                     std::to_string(domain), "--dds-config", LoopbackConfig()};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  TempDir dir;
  uint32_t domain;
  Daemon daemon;
  DdsOperator op;
  std::unique_ptr<RobotClient> a, b;
  wire::GoalInfo first_a, first_b;
};

void ExpectAck(const std::optional<wire::ServerMessage>& answer) {
  ASSERT_TRUE(answer) << "no answer on rt/vorex/command_answer";
  EXPECT_TRUE(answer->has_command_ack()) << answer->DebugString();
}

TEST(DdsOperatorTest, EventsOfTheEpisodeArriveOnTheEventsTopic) {
  DdsOperated f("dds-op-events");
  const std::optional<wire::FleetEvent> given = f.op.Await(wire::FleetEvent::GOAL_GIVEN);
  ASSERT_TRUE(given);
  EXPECT_EQ(given->robot_name(), "alpha");
  EXPECT_EQ(given->step(), 1u);
  ASSERT_TRUE(f.first_a.target);
  ASSERT_TRUE(given->has_goal());
  EXPECT_EQ(given->goal().x(), f.first_a.target->x);
  const std::optional<wire::FleetEvent> coverage = f.op.Await(wire::FleetEvent::COVERAGE);
  ASSERT_TRUE(coverage);
  EXPECT_GT(coverage->known_share(), 0.0);
}

TEST(DdsOperatorTest, PauseOverDdsAnswersPausedAndIsAnEvent) {
  DdsOperated f("dds-op-pause");
  ExpectAck(f.op.Do(wire::OperatorCommand::PAUSE));
  EXPECT_TRUE(f.op.Await(wire::FleetEvent::PAUSED));
  f.a->SendGoalRequest(2.0);
  EXPECT_EQ(f.a->AwaitGoal().no_target, NoTargetReason::kPaused);
  const std::optional<wire::FleetEvent> told = f.op.Await(wire::FleetEvent::GOAL_GIVEN);
  ASSERT_TRUE(told);
  EXPECT_EQ(told->no_target_reason(), wire::Goal::PAUSED);
}

TEST(DdsOperatorTest, ResumeOverDdsLetsTheRoundGoOn) {
  DdsOperated f("dds-op-resume");
  ExpectAck(f.op.Do(wire::OperatorCommand::PAUSE));
  ExpectAck(f.op.Do(wire::OperatorCommand::RESUME));
  EXPECT_TRUE(f.op.Await(wire::FleetEvent::RESUMED));
  f.a->ReportOutcome(GoalStatus::kReached, 1.5);
  f.b->ReportOutcome(GoalStatus::kReached, 1.5);
  f.a->SendGoalRequest(2.0);
  f.b->SendGoalRequest(2.0);
  EXPECT_EQ(f.a->AwaitGoal().step, 2);
  EXPECT_EQ(f.b->AwaitGoal().step, 2);
}

TEST(DdsOperatorTest, StopOverDdsEndsTheEpisodeAsStopped) {
  DdsOperated f("dds-op-stop");
  ExpectAck(f.op.Do(wire::OperatorCommand::STOP));
  EXPECT_TRUE(f.op.Await(wire::FleetEvent::STOPPED));
  const std::optional<wire::FleetEvent> ended = f.op.Await(wire::FleetEvent::EPISODE_ENDED);
  ASSERT_TRUE(ended);
  EXPECT_EQ(ended->end_reason(), "stopped");
  f.a->SendGoalRequest(2.0);
  EXPECT_EQ(f.a->AwaitGoal().no_target, NoTargetReason::kStopped);
}

TEST(DdsOperatorTest, ReturnHomeOverDdsSendsTheRobotsHome) {
  DdsOperated f("dds-op-home");
  ExpectAck(f.op.Do(wire::OperatorCommand::RETURN_HOME));
  EXPECT_TRUE(f.op.Await(wire::FleetEvent::RETURNING_HOME));
  f.a->Observe(2.0, {2.0, 1.0, 0.0}, OpenScan());
  f.a->SendGoalRequest(2.0);
  const wire::GoalInfo home = f.a->AwaitGoal();
  ASSERT_TRUE(home.target);
  EXPECT_EQ(home.target->x, 0.0);
  const std::optional<wire::FleetEvent> told = f.op.Await(wire::FleetEvent::GOAL_GIVEN);
  ASSERT_TRUE(told);
  EXPECT_EQ(told->detail(), "home");
}

TEST(DdsOperatorTest, RetireAndRestoreOverDds) {
  DdsOperated f("dds-op-retire");
  ExpectAck(f.op.Do(wire::OperatorCommand::RETIRE, "bravo"));
  const std::optional<wire::FleetEvent> retired = f.op.Await(wire::FleetEvent::ROBOT_RETIRED);
  ASSERT_TRUE(retired);
  EXPECT_EQ(retired->robot_name(), "bravo");
  f.b->SendGoalRequest(2.0);
  EXPECT_EQ(f.b->AwaitGoal().no_target, NoTargetReason::kOutOfService);
  ExpectAck(f.op.Do(wire::OperatorCommand::RESTORE, "1"));
  const std::optional<wire::FleetEvent> restored = f.op.Await(wire::FleetEvent::ROBOT_RESTORED);
  ASSERT_TRUE(restored);
  EXPECT_EQ(restored->robot_id(), 1u);
}

TEST(DdsOperatorTest, TargetCoverageOverDdsMakesTheRobotsDone) {
  DdsOperated f("dds-op-target");
  ExpectAck(f.op.Do(wire::OperatorCommand::SET_TARGET_COVERAGE, "", 1e-6));
  const std::optional<wire::FleetEvent> set = f.op.Await(wire::FleetEvent::TARGET_COVERAGE_SET);
  ASSERT_TRUE(set);
  EXPECT_DOUBLE_EQ(set->known_share(), 1e-6);
  f.a->SendGoalRequest(2.0);
  f.b->SendGoalRequest(2.0);
  EXPECT_EQ(f.a->AwaitGoal().no_target, NoTargetReason::kDone);
  EXPECT_EQ(f.b->AwaitGoal().no_target, NoTargetReason::kDone);
}

TEST(DdsOperatorTest, ABadCommandOrAWrongTokenIsAnsweredWithOneErrorNamingIt) {
  DdsOperated f("dds-op-bad", {"--operator-token", "boss"});
  // (This operator has no token: refused; one with the token is served.)
  const std::optional<wire::ServerMessage> refused = f.op.Do(wire::OperatorCommand::PAUSE);
  ASSERT_TRUE(refused);
  ASSERT_TRUE(refused->has_error()) << refused->DebugString();
  EXPECT_EQ(refused->error().code(), wire::Error::BAD_TOKEN);
  EXPECT_EQ(refused->error().request_id(), 1u);
  DdsOperator boss(f.domain, "boss");
  ASSERT_TRUE(boss.Connected());
  const std::optional<wire::ServerMessage> unknown =
      boss.Do(wire::OperatorCommand::RETIRE, "charlie");
  ASSERT_TRUE(unknown);
  ASSERT_TRUE(unknown->has_error());
  EXPECT_EQ(unknown->error().code(), wire::Error::BAD_COMMAND);
  EXPECT_NE(unknown->error().message().find("\"charlie\""), std::string::npos);
  ExpectAck(boss.Do(wire::OperatorCommand::PAUSE));
  EXPECT_TRUE(boss.Await(wire::FleetEvent::PAUSED));
}

}  // namespace
}  // namespace vorex
