// Robots that join, leave and come back (issue 12), against a real vorexd: a robot that joins a
// running episode, one that disconnects and reconnects with its name (TCP and DDS), and a
// robot of a simulated fleet killed mid-run (`vorex fleet` processes). Every wait is for
// something to happen (long deadlines that only a hang reaches), never a sleep.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "client/dds_link.h"
#include "client/robot_client.h"
#include "client/tcp_link.h"
#include "proto/convert.h"
#include "storage/run_store.h"
#include "tests/daemon_process.h"
#include "tests/dds_domain.h"
#include "tests/open_scan.h"

namespace vorex {
namespace {

using testing::ChildProcess;
using testing::Daemon;
using testing::RunCommand;
using testing::TempDir;

constexpr std::chrono::minutes kWait{2};

std::string LoopbackConfig() {
  return std::string(std::getenv("VOREX_SOURCE_DIR")) + "/deploy/cyclonedds-loopback.xml";
}

using testing::OpenScan;

wire::HelloInfo HelloFor(const std::string& name, Pose2 start) {
  wire::HelloInfo hello;
  hello.robot_name = name;
  hello.start_pose = start;
  hello.map_hint = GridGeometry(0.1, {-10.0, -10.0}, {200, 200});
  hello.episode_seed = 3;
  return hello;
}

// An operator's watching connection (TCP), as in tests/operator_test.cc.
class Watcher {
 public:
  explicit Watcher(const Daemon& d) : link_(MakeTcpLink("127.0.0.1", d.port())) {
    wire::ClientMessage hello;
    hello.mutable_operator_hello()->set_protocol_version(wire::kProtocolVersion);
    hello.mutable_operator_hello()->set_client_name("fleet_membership_test");
    hello.mutable_operator_hello()->set_watch(true);
    link_->Send(hello);
    const std::optional<wire::ServerMessage> welcome = link_->Receive(kWait);
    if (!welcome || !welcome->has_operator_welcome()) throw std::runtime_error("no welcome");
  }
  // The next event (nullopt when the connection ends, or after kWait).
  std::optional<wire::FleetEvent> Next() {
    for (;;) {
      const std::optional<wire::ServerMessage> m = link_->Receive(kWait);
      if (!m || m->has_bye()) return std::nullopt;
      if (m->has_event()) return m->event();
    }
  }
  // The next event of "kind" whose robot is "robot" (any robot when empty).
  std::optional<wire::FleetEvent> Await(wire::FleetEvent::Kind kind,
                                        const std::string& robot = "") {
    for (;;) {
      std::optional<wire::FleetEvent> e = Next();
      if (!e || (e->kind() == kind && (robot.empty() || e->robot_name() == robot))) return e;
    }
  }

 private:
  std::unique_ptr<RobotLink> link_;
};

// One robot of a scripted fleet: says where it is and asks.
struct Scripted {
  std::unique_ptr<RobotClient> client;
  Pose2 pose;
  void Ask(double stamp) {
    client->Observe(stamp, pose, OpenScan());
    client->SendGoalRequest(stamp);
  }
};

using LinkMaker = std::function<std::unique_ptr<RobotLink>()>;

// Two robots, then a third that joins the running episode, then the first disconnected and back
// with its name: the same id in the same episode, in every round again.
void JoinLeaveAndComeBack(const Daemon& d, const LinkMaker& link) {
  Watcher watch(d);
  std::map<std::string, Scripted> robots;
  auto join = [&](const std::string& name, Pose2 start) {
    Scripted& r = robots[name];
    r.client = std::make_unique<RobotClient>(link(), kWait);
    r.pose = start;
    return r.client->Hello(HelloFor(name, start));
  };
  const wire::WelcomeInfo wa = join("alpha", {0.0, 0.0, 0.0});
  const wire::WelcomeInfo wb = join("bravo", {1.0, 0.0, 0.0});
  EXPECT_EQ(wb.episode_id, wa.episode_id);
  const auto round = [&](const std::vector<std::string>& names, double stamp) {
    std::map<std::string, wire::GoalInfo> goals;
    for (const std::string& n : names) robots.at(n).Ask(stamp);
    for (const std::string& n : names) goals[n] = robots.at(n).client->AwaitGoal();
    for (const std::string& n : names) {
      if (goals[n].target) robots.at(n).client->ReportOutcome(GoalStatus::kReached, stamp + 0.5);
    }
    return goals;
  };
  auto g1 = round({"alpha", "bravo"}, 1.0);
  EXPECT_EQ(g1["alpha"].step, 1);
  // Charlie joins the running episode: a goal from the next round.
  const wire::WelcomeInfo wc = join("charlie", {0.0, 1.0, 0.0});
  EXPECT_EQ(wc.episode_id, wa.episode_id);
  EXPECT_EQ(wc.robot.value, 2);
  auto g2 = round({"alpha", "bravo", "charlie"}, 2.0);
  EXPECT_TRUE(g2["charlie"].target) << "the newcomer's first round gives it a goal";
  EXPECT_EQ(g2["charlie"].step, 1);
  EXPECT_EQ(g2["alpha"].step, 2);
  // Alpha's connection drops (no Bye): the others' rounds go on without it.
  robots.at("alpha").client.reset();
  const std::optional<wire::FleetEvent> left = watch.Await(wire::FleetEvent::ROBOT_LEFT, "alpha");
  ASSERT_TRUE(left);
  EXPECT_NE(left->detail().find("disconnected"), std::string::npos) << left->detail();
  auto g3 = round({"bravo", "charlie"}, 3.0);
  EXPECT_EQ(g3["bravo"].step, 3);
  // Back with its name: its own id in the same episode, and in the next round again.
  const wire::WelcomeInfo back = join("alpha", {0.0, 0.0, 0.0});
  const std::optional<wire::FleetEvent> rejoined =
      watch.Await(wire::FleetEvent::ROBOT_JOINED, "alpha");
  ASSERT_TRUE(rejoined);
  EXPECT_NE(rejoined->detail().find("reconnected"), std::string::npos) << rejoined->detail();
  EXPECT_EQ(back.robot.value, 0);
  EXPECT_EQ(back.episode_id, wa.episode_id);
  auto g4 = round({"alpha", "bravo", "charlie"}, 4.0);
  EXPECT_EQ(g4["alpha"].step, 3) << "its steps go on from before";
  EXPECT_EQ(g4["bravo"].step, 4);
  for (auto& [name, r] : robots) r.client->Bye("done");
}

TEST(FleetMembershipTest, JoinLeaveAndReconnectOverTcp) {
  TempDir dir("membership-tcp");
  Daemon d(dir.path(), {"--strategy", "nearest"});
  JoinLeaveAndComeBack(d, [&] { return MakeTcpLink("127.0.0.1", d.port()); });
  EXPECT_EQ(d.Stop(), 0);
}

TEST(FleetMembershipTest, JoinLeaveAndReconnectOverDds) {
  TempDir dir("membership-dds");
  const uint32_t domain = testing::LeaseDdsDomain();
  Daemon d(dir.path(), {"--strategy", "nearest", "--dds-domain", std::to_string(domain),
                        "--dds-config", LoopbackConfig()});
  DdsLinkOptions options;
  options.cyclone_config = "file://" + LoopbackConfig();
  JoinLeaveAndComeBack(d, [&] { return MakeDdsLink(domain, options); });
  EXPECT_EQ(d.Stop(), 0);
}

// Four robots on the hall, one of them (a fleet process of its own) killed with SIGKILL at
// round 5: the others take over its cell (it is out of every later decision) and the episode
// reaches the target coverage.
TEST(FleetMembershipTest, ARobotKilledMidRunLeavesTheOthersToReachTheTarget) {
  TempDir dir("membership-kill");
  std::string fleet_out;
  int fleet_code = -1;
  std::optional<wire::FleetEvent> ended;
  bool killed = false;
  {
    Daemon d(dir.path(), {"--strategy", "voronoi", "--silence-timeout", "10"});
    Watcher watch(d);
    std::thread fleet([&] {
      std::tie(fleet_out, fleet_code) =
          RunCommand(std::string(VOREX_CLI) + " fleet --server " + d.url() +
                     " --world hall --robots 3 --fleet-size 4 --seed 7 --json 2>/dev/null");
    });
    struct Joiner {
      std::thread& t;
      ~Joiner() {
        if (t.joinable()) t.join();
      }
    } joiner{fleet};
    ChildProcess lost(VOREX_CLI,
                      {"fleet", "--server", d.url(), "--world", "hall", "--robots", "1",
                       "--fleet-size", "4", "--seed", "8", "--name-prefix", "lost_"},
                      dir.path() / "lost.log");
    for (;;) {
      const std::optional<wire::FleetEvent> e = watch.Next();
      ASSERT_TRUE(e) << "the episode ended before round 5";
      if (e->kind() == wire::FleetEvent::COVERAGE && e->step() >= 5) break;
    }
    lost.Signal(SIGKILL);
    killed = lost.Wait() == 128 + SIGKILL;
    const std::optional<wire::FleetEvent> left =
        watch.Await(wire::FleetEvent::ROBOT_LEFT, "lost_robot0");
    ASSERT_TRUE(left);
    EXPECT_NE(left->detail().find("disconnected"), std::string::npos) << left->detail();
    ended = watch.Await(wire::FleetEvent::EPISODE_ENDED);
    fleet.join();
    EXPECT_EQ(d.Stop(), 0);
  }
  EXPECT_TRUE(killed) << "the lost robot's fleet had ended before the kill";
  ASSERT_EQ(fleet_code, 0) << fleet_out;
  const nlohmann::json result = nlohmann::json::parse(fleet_out.substr(0, fleet_out.find('\n')));
  EXPECT_TRUE(result["success"].get<bool>()) << fleet_out;
  ASSERT_TRUE(ended);
  EXPECT_EQ(ended->end_reason(), "success");
  RunStore store(dir.path() / "vorex.db", RunStoreOptions{.read_only = true});
  const EpisodeId episode{static_cast<int64_t>(ended->episode_id())};
  EXPECT_EQ(store.GetEpisode(episode)->status, EpisodeStatus::kSuccess);
  // After its last decision the lost robot is in none: the other three decide every round.
  const std::vector<StoredDecision> decisions = store.ListDecisions(episode);
  int lost_last = -1;
  std::set<int> robots;
  for (size_t k = 0; k < decisions.size(); ++k) {
    robots.insert(decisions[k].robot_index);
    if (decisions[k].robot_name == "lost_robot0") lost_last = static_cast<int>(k);
  }
  EXPECT_EQ(robots.size(), 4u);
  ASSERT_GE(lost_last, 0);
  int after = 0;
  for (size_t k = static_cast<size_t>(lost_last) + 1; k < decisions.size(); ++k) {
    EXPECT_NE(decisions[k].robot_name, "lost_robot0");
    ++after;
  }
  EXPECT_GT(after, 3) << "the others went on deciding after the kill";
}

}  // namespace
}  // namespace vorex
