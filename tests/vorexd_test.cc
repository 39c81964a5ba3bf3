// vorexd as a user runs it: a real daemon process on loopback (port 0, its own temporary
// directory and database), real robot clients over TCP, the `vorex` binary as the fleet.
// Covers: the fleet over the wire equals `vorex sim` in-process; runs land in SQLite and
// `vorex runs` shows them; kill -9 loses no answered decision; every bad input of issue 4
// gets one clear error while the server keeps serving; lost robots; clean shutdown; and the
// limits of issue 9 (a locked database, floods, idle connections, running out of descriptors,
// a lying fleet size, listening beyond loopback without a token).

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "client/robot_client.h"
#include "client/tcp_link.h"
#include "proto/framing.h"
#include "storage/run_store.h"
#include "tests/daemon_process.h"
#include "tests/open_scan.h"

namespace vorex {
namespace {

using testing::Daemon;
using testing::RunCommand;
using testing::TempDir;
using wire::Error;

// ---------------------------------------------------------------------------------------
// Helpers.

nlohmann::json WithoutWall(nlohmann::json j) {
  j.erase("wall_s");
  j.erase("server");
  return j;
}

nlohmann::json RunJson(const std::string& args) {
  const auto [out, code] = RunCommand(std::string(VOREX_CLI) + " " + args + " --json");
  EXPECT_EQ(code, 0) << args << "\n" << out;
  return nlohmann::json::parse(out.substr(0, out.find('\n')));
}

using testing::OpenScan;

wire::HelloInfo HelloFor(const std::string& name, const std::string& token = "",
                         uint32_t fleet_size = 0) {
  wire::HelloInfo hello;
  hello.fleet_token = token;
  hello.robot_name = name;
  hello.start_pose = {0.0, 0.0, 0.0};
  hello.fleet_size = fleet_size;
  hello.map_hint = GridGeometry(0.1, {-10.0, -10.0}, {200, 200});
  return hello;
}

std::unique_ptr<RobotClient> Connect(const Daemon& d) {
  return std::make_unique<RobotClient>(MakeTcpLink("127.0.0.1", d.port()),
                                       std::chrono::seconds(20));
}

// A raw TCP connection for bytes no well-behaved client sends.
class RawConnection {
 public:
  explicit RawConnection(uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      throw std::runtime_error("connect failed");
    }
  }
  ~RawConnection() { ::close(fd_); }
  void Write(std::string_view bytes) {
    ASSERT_EQ(::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(bytes.size()));
  }
  void Write(const wire::ClientMessage& message) { Write(wire::EncodeFrame(message)); }
  // Like Write, but false (instead of a test failure) when the server has closed.
  bool TryWrite(const wire::ClientMessage& message) {
    const std::string bytes = wire::EncodeFrame(message);
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  void ShutdownWrite() { ::shutdown(fd_, SHUT_WR); }
  // Whether the server has sent something (or closed) that is not read yet.
  bool Readable() {
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, 0) > 0;
  }
  // The next server message, nullopt when the server closed the connection (or after 20 s).
  std::optional<wire::ServerMessage> Read() {
    for (;;) {
      const wire::FrameResult frame = decoder_.Next();
      if (frame.status == wire::FrameStatus::kFrame) {
        return wire::ParseServerMessage(frame.body).message;
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20000) <= 0) return std::nullopt;
      char buffer[4096];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) return std::nullopt;
      decoder_.Feed(std::string_view(buffer, static_cast<size_t>(n)));
    }
  }
  // Expects one Error with "code", then the connection closed by the server.
  void ExpectErrorAndClose(Error::Code code) {
    const std::optional<wire::ServerMessage> m = Read();
    ASSERT_TRUE(m.has_value()) << "no answer";
    ASSERT_TRUE(m->has_error()) << m->DebugString();
    EXPECT_EQ(m->error().code(), code) << m->error().message();
    EXPECT_FALSE(m->error().message().empty());
    EXPECT_FALSE(Read().has_value()) << "the server should close the connection";
  }
  wire::WelcomeInfo Hello(const wire::HelloInfo& hello) {
    wire::ClientMessage m;
    *m.mutable_hello() = wire::ToWire(hello);
    Write(m);
    const std::optional<wire::ServerMessage> reply = Read();
    if (!reply || !reply->has_welcome()) throw std::runtime_error("no welcome");
    return wire::FromWire(reply->welcome()).value();
  }

 private:
  int fd_ = -1;
  wire::FrameDecoder decoder_{1 << 20};
};

wire::ClientMessage HelloMessage(const wire::HelloInfo& hello) {
  wire::ClientMessage m;
  *m.mutable_hello() = wire::ToWire(hello);
  return m;
}

wire::ClientMessage ObservationMessage(RobotId robot, double stamp, const LaserScan& scan) {
  wire::ClientMessage m;
  *m.mutable_observation() = wire::ToWire(wire::ObservationInfo{robot, stamp, {0, 0, 0}, scan});
  return m;
}

wire::ClientMessage RequestMessage(RobotId robot, double stamp) {
  wire::ClientMessage m;
  *m.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{robot, stamp});
  return m;
}

// A configuration file in "dir" holding "yaml"; its path.
std::string ConfigFile(const std::filesystem::path& dir, const std::string& yaml) {
  static int count = 0;
  const std::filesystem::path file = dir / ("vorexd-" + std::to_string(++count) + ".yaml");
  std::ofstream(file) << yaml;
  return file.string();
}

// A process's resident memory [bytes], from /proc.
int64_t ResidentBytes(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6)) * 1024;
  }
  return -1;
}

std::string IntegrityCheck(const std::filesystem::path& db) {
  RunStore store(db, RunStoreOptions{.read_only = true});
  Statement s = store.database().Prepare("PRAGMA integrity_check");
  s.Step();
  return s.ColumnText(0);
}

// ---------------------------------------------------------------------------------------
// The fleet over TCP is the in-process episode.

class FleetMatchesSimTest : public ::testing::TestWithParam<std::string> {};

TEST_P(FleetMatchesSimTest, OfficeSyncEpisodeIsIdenticalOverTcp) {
  const std::string strategy = GetParam();
  TempDir dir("fleet-" + strategy);
  Daemon d(dir.path(), {"--strategy", strategy});
  const std::string episode = "--world office --robots 2 --seed 3 --schedule sync";
  const nlohmann::json fleet = RunJson("fleet --server " + d.url() + " " + episode);
  const nlohmann::json sim = RunJson("sim --strategy " + strategy + " " + episode);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_TRUE(fleet["success"].get<bool>());
  ASSERT_TRUE(fleet.contains("server"));
  const int64_t run = fleet["server"]["run"].get<int64_t>();
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();

  // Stored: the run, its episode with the simulator's true coverage, every decision.
  RunStore store(d.db(), RunStoreOptions{.read_only = true});
  const std::optional<RunDetails> details = store.GetRun(RunId{run});
  ASSERT_TRUE(details.has_value());
  EXPECT_EQ(details->run.status, RunStatus::kFinished);
  EXPECT_EQ(details->run.strategy, strategy);
  ASSERT_EQ(details->episodes.size(), 1u);
  const StoredEpisode& e = details->episodes[0];
  EXPECT_EQ(e.status, EpisodeStatus::kSuccess);
  EXPECT_EQ(e.steps, fleet["steps"].get<int>());
  ASSERT_TRUE(e.true_coverage.has_value());
  EXPECT_DOUBLE_EQ(*e.true_coverage, fleet["coverage"].get<double>());
  const std::vector<StoredDecision> decisions = store.ListDecisions(e.id);
  EXPECT_GE(static_cast<int>(decisions.size()), 2 * fleet["steps"].get<int>() - 1);
  // The strategy's own record: cost and rrt decide in no cell, so none is stored.
  for (const StoredDecision& dec : decisions) {
    EXPECT_EQ(dec.cell_kind, CellKind::kNone);
    EXPECT_TRUE(dec.cell.empty());
    EXPECT_TRUE(dec.cell_runs.empty());
  }
  EXPECT_FALSE(store.ListStepMetrics(e.id).empty());

  // And `vorex runs` shows it.
  const auto [shown, code] = RunCommand(std::string(VOREX_CLI) + " runs show " +
                                        std::to_string(run) + " --db " + d.db().string());
  EXPECT_EQ(code, 0);
  EXPECT_NE(shown.find("success"), std::string::npos) << shown;
  EXPECT_NE(shown.find("robot1"), std::string::npos) << shown;
}

INSTANTIATE_TEST_SUITE_P(Strategies, FleetMatchesSimTest, ::testing::Values("cost", "rrt"));

// The decision records vorexd stores for a fleet are the ones `vorex sim --db` stores for the
// same episode, field by field, cells included (issue 10: one record, nobody recomputes it).
void ExpectSameDecisionRecords(const std::filesystem::path& daemon_db,
                               const std::filesystem::path& sim_db) {
  RunStore fleet_store(daemon_db, RunStoreOptions{.read_only = true});
  RunStore sim_store(sim_db, RunStoreOptions{.read_only = true});
  const auto fleet_runs = fleet_store.ListRuns();
  const auto sim_runs = sim_store.ListRuns();
  ASSERT_EQ(fleet_runs.size(), 1u);
  ASSERT_EQ(sim_runs.size(), 1u);
  const auto fleet_run = fleet_store.GetRun(fleet_runs[0].id);
  const auto sim_run = sim_store.GetRun(sim_runs[0].id);
  ASSERT_EQ(fleet_run->episodes.size(), 1u);
  ASSERT_EQ(sim_run->episodes.size(), 1u);
  EXPECT_EQ(fleet_run->episodes[0].status, sim_run->episodes[0].status);
  const std::vector<StoredDecision> a = fleet_store.ListDecisions(fleet_run->episodes[0].id);
  const std::vector<StoredDecision> b = sim_store.ListDecisions(sim_run->episodes[0].id);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  int geodesic = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    SCOPED_TRACE("decision " + std::to_string(k));
    EXPECT_EQ(a[k].robot_index, b[k].robot_index);
    EXPECT_EQ(a[k].robot_name, b[k].robot_name);
    EXPECT_EQ(a[k].step, b[k].step);
    EXPECT_EQ(a[k].stamp_s, b[k].stamp_s);
    EXPECT_EQ(a[k].pose, b[k].pose);
    EXPECT_EQ(a[k].target, b[k].target);
    EXPECT_EQ(a[k].no_target, b[k].no_target);
    EXPECT_EQ(a[k].out_of_time, b[k].out_of_time);
    EXPECT_EQ(a[k].cell_kind, b[k].cell_kind);
    EXPECT_EQ(a[k].cell, b[k].cell);
    EXPECT_EQ(a[k].cell_runs, b[k].cell_runs);
    EXPECT_EQ(a[k].cell_geometry, b[k].cell_geometry);
    EXPECT_EQ(a[k].outcome, b[k].outcome);
    EXPECT_EQ(a[k].outcome_stamp_s, b[k].outcome_stamp_s);
    geodesic += a[k].cell_kind == CellKind::kGeodesic && !a[k].cell_runs.empty();
  }
  EXPECT_GT(geodesic, 0) << "voronoi decides in geodesic cells";
}

TEST(FleetRecordsMatchSimTest, StoredDecisionRecordsAreTheSimsFieldByFieldOverTcp) {
  TempDir dir("records-tcp");
  Daemon d(dir.path(), {"--strategy", "voronoi"});
  const std::string episode = "--world office --robots 2 --seed 3 --schedule sync";
  const std::filesystem::path sim_db = dir.path() / "sim.db";
  const nlohmann::json fleet = RunJson("fleet --server " + d.url() + " " + episode);
  const nlohmann::json sim =
      RunJson("sim --strategy voronoi --db " + sim_db.string() + " " + episode);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  ExpectSameDecisionRecords(d.db(), sim_db);
}

// A DDS domain of this test's own, restricted to loopback by the shipped Cyclone
// configuration.
uint32_t TestDomain() { return testing::LeaseDdsDomain(); }

std::string LoopbackConfig() {
  return std::string(std::getenv("VOREX_SOURCE_DIR")) + "/deploy/cyclonedds-loopback.xml";
}

TEST(VorexdDdsTest, OfficeSyncEpisodeIsIdenticalOverDds) {
  TempDir dir("fleet-dds");
  const std::string domain = std::to_string(TestDomain());
  Daemon d(dir.path(),
           {"--dds-domain", domain, "--dds-config", LoopbackConfig(), "--dds-loopback"});
  const std::string episode = "--world office --robots 2 --seed 3 --schedule sync";
  const nlohmann::json fleet = RunJson("fleet --server dds://" + domain + " --dds-config " +
                                       LoopbackConfig() + " " + episode);
  const nlohmann::json sim = RunJson("sim --strategy cost " + episode);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_TRUE(fleet["success"].get<bool>());
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  RunStore store(d.db(), RunStoreOptions{.read_only = true});
  const std::optional<RunDetails> details =
      store.GetRun(RunId{fleet["server"]["run"].get<int64_t>()});
  ASSERT_TRUE(details.has_value());
  ASSERT_EQ(details->episodes.size(), 1u);
  EXPECT_EQ(details->episodes[0].status, EpisodeStatus::kSuccess);
  EXPECT_EQ(details->episodes[0].steps, fleet["steps"].get<int>());
}

TEST(VorexdDdsTest, StoredDecisionRecordsAreTheSimsFieldByFieldOverDds) {
  TempDir dir("records-dds");
  const std::string domain = std::to_string(TestDomain());
  Daemon d(dir.path(), {"--strategy", "voronoi", "--dds-domain", domain, "--dds-config",
                        LoopbackConfig(), "--dds-loopback"});
  const std::string episode = "--world office --robots 2 --seed 3 --schedule sync";
  const std::filesystem::path sim_db = dir.path() / "sim.db";
  const nlohmann::json fleet = RunJson("fleet --server dds://" + domain + " --dds-config " +
                                       LoopbackConfig() + " " + episode);
  const nlohmann::json sim =
      RunJson("sim --strategy voronoi --db " + sim_db.string() + " " + episode);
  EXPECT_EQ(WithoutWall(fleet), WithoutWall(sim));
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  ExpectSameDecisionRecords(d.db(), sim_db);
}

TEST(VorexdDdsTest, ADdsFleetNeedsTheTokenOfAServerThatHasOne) {
  TempDir dir("dds-token");
  const std::string domain = std::to_string(TestDomain());
  Daemon d(dir.path(), {"--dds-domain", domain, "--dds-config", LoopbackConfig(), "--token", "s3"});
  const std::string fleet = std::string(VOREX_CLI) + " fleet --server dds://" + domain +
                            " --dds-config " + LoopbackConfig() + " --world corridor";
  const auto [refused, code] = RunCommand(fleet + " 2>&1");
  EXPECT_EQ(code, 1) << refused;
  EXPECT_NE(refused.find("BAD_TOKEN"), std::string::npos) << refused;
  const auto [admitted, ok] = RunCommand(fleet + " --token s3 2>&1");
  EXPECT_EQ(ok, 0) << admitted;
  EXPECT_NE(admitted.find("SUCCESS"), std::string::npos) << admitted;
  EXPECT_EQ(d.Stop(), 0);
}

TEST(VorexdTest, SuccessiveFleetsAreSuccessiveEpisodesOfOneRun) {
  TempDir dir("episodes");
  Daemon d(dir.path());
  const nlohmann::json a = RunJson("fleet --server " + d.url() + " --world corridor --seed 1");
  const nlohmann::json b = RunJson("fleet --server " + d.url() + " --world corridor --seed 2");
  EXPECT_EQ(a["server"]["run"], b["server"]["run"]);
  EXPECT_NE(a["server"]["episode"], b["server"]["episode"]);
  EXPECT_EQ(d.Stop(), 0);
  RunStore store(d.db(), RunStoreOptions{.read_only = true});
  EXPECT_EQ(store.GetRun(RunId{a["server"]["run"].get<int64_t>()})->episodes.size(), 2u);
}

// ---------------------------------------------------------------------------------------
// Durability.

TEST(VorexdTest, KillNineKeepsEveryAnsweredDecision) {
  TempDir dir("kill9");
  std::vector<wire::GoalInfo> answered;
  std::filesystem::path db;
  {
    Daemon d(dir.path());
    db = d.db();
    auto robot = Connect(d);
    const RobotSpec spec;
    robot->Hello(HelloFor("robot0", "", 1));
    Pose2 pose{0.0, 0.0, 0.0};
    for (int k = 0; k < 6; ++k) {
      robot->Observe(k * 10.0, pose, OpenScan(spec));
      answered.push_back(robot->RequestGoal(k * 10.0 + 0.1));
      if (answered.back().target) pose = *answered.back().target;
      robot->ReportOutcome(GoalStatus::kReached, k * 10.0 + 5.0);
    }
    d.process().Signal(SIGKILL);
    EXPECT_EQ(d.process().Wait(), 128 + SIGKILL);
  }
  EXPECT_EQ(IntegrityCheck(db), "ok");
  {
    RunStore store(db, RunStoreOptions{.read_only = true});
    const std::vector<StoredRun> runs = store.ListRuns();
    ASSERT_EQ(runs.size(), 1u);
    EXPECT_EQ(runs[0].status, RunStatus::kRunning);  // nobody has closed it yet
    const std::optional<RunDetails> details = store.GetRun(runs[0].id);
    ASSERT_EQ(details->episodes.size(), 1u);
    const std::vector<StoredDecision> stored = store.ListDecisions(details->episodes[0].id);
    ASSERT_EQ(stored.size(), answered.size());
    for (size_t k = 0; k < answered.size(); ++k) {
      EXPECT_EQ(stored[k].step, answered[k].step);
      ASSERT_EQ(stored[k].target.has_value(), answered[k].target.has_value());
      if (stored[k].target) {
        EXPECT_EQ(stored[k].target->x, answered[k].target->x);
        EXPECT_EQ(stored[k].target->y, answered[k].target->y);
      }
    }
  }
  // The next daemon on the same file, told not to resume, marks what the killed one left open.
  {
    Daemon again(dir.path(), {"--resume-grace", "0"});
    EXPECT_EQ(again.Stop(), 0);
  }
  RunStore store(db, RunStoreOptions{.read_only = true});
  const std::vector<StoredRun> runs = store.ListRuns();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].status, RunStatus::kInterrupted);
  EXPECT_EQ(store.GetRun(runs[0].id)->episodes[0].status, EpisodeStatus::kInterrupted);
  EXPECT_EQ(runs[1].status, RunStatus::kFinished);
}

// The kill campaign in the tree: ten daemons on one file, each killed with SIGKILL after a
// different number of goals, the last time with a request in flight. Every kill leaves an
// intact file holding every goal the robot received (the one in flight may or may not be
// there: it was stored before it was sent, if it was sent), and the next daemon goes on.
TEST(VorexdTest, KillNineTenTimesLosesNoReceivedGoal) {
  TempDir dir("kill9x10");
  const RobotSpec spec;
  for (int kill = 0; kill < 10; ++kill) {
    std::vector<wire::GoalInfo> answered;
    std::filesystem::path db;
    {
      // (Not resuming: each daemon's run is a new one; tests/resume_test.cc resumes.)
      Daemon d(dir.path(), {"--resume-grace", "0"});
      db = d.db();
      auto robot = Connect(d);
      robot->Hello(HelloFor("robot0", "", 1));
      Pose2 pose{0.0, 0.0, 0.0};
      const int goals = 1 + (kill * 3) % 7;
      for (int k = 0; k <= goals; ++k) {
        robot->Observe(k * 10.0, pose, OpenScan(spec));
        if (k == goals) {
          robot->SendGoalRequest(k * 10.0 + 0.1);  // in flight when the kill comes
          break;
        }
        answered.push_back(robot->RequestGoal(k * 10.0 + 0.1));
        if (answered.back().target) pose = *answered.back().target;
        robot->ReportOutcome(GoalStatus::kReached, k * 10.0 + 5.0);
      }
      d.process().Signal(SIGKILL);
      EXPECT_EQ(d.process().Wait(), 128 + SIGKILL);
    }
    ASSERT_EQ(IntegrityCheck(db), "ok") << "kill " << kill;
    RunStore store(db, RunStoreOptions{.read_only = true});
    const std::vector<StoredRun> runs = store.ListRuns();
    ASSERT_EQ(runs.size(), static_cast<size_t>(kill + 1));
    const std::optional<RunDetails> details = store.GetRun(runs.back().id);
    ASSERT_EQ(details->episodes.size(), 1u) << "kill " << kill;
    const std::vector<StoredDecision> stored = store.ListDecisions(details->episodes[0].id);
    ASSERT_GE(stored.size(), answered.size()) << "kill " << kill;
    ASSERT_LE(stored.size(), answered.size() + 1) << "kill " << kill;
    for (size_t k = 0; k < answered.size(); ++k) EXPECT_EQ(stored[k].step, answered[k].step);
  }
}

TEST(VorexdTest, KillNineDuringAFleetLeavesAnIntactDatabase) {
  TempDir dir("kill9-fleet");
  Daemon d(dir.path());
  // A long episode in the background; the daemon dies under it.
  const std::string command = std::string(VOREX_CLI) + " fleet --server " + d.url() +
                              " --world hall --robots 4 --seed 5 --timeout 5 >/dev/null 2>&1 &";
  ASSERT_EQ(std::system(command.c_str()), 0);
  // Wait until decisions are being written.
  for (int i = 0; i < 400; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    if (!std::filesystem::exists(d.db())) continue;
    RunStore store(d.db(), RunStoreOptions{.read_only = true});
    Statement s = store.database().Prepare("SELECT count(*) FROM decisions");
    s.Step();
    if (s.ColumnInt(0) >= 8) break;
  }
  d.process().Signal(SIGKILL);
  d.process().Wait();
  EXPECT_EQ(IntegrityCheck(d.db()), "ok");
  RunStore store(d.db(), RunStoreOptions{.read_only = true});
  Statement s = store.database().Prepare("SELECT count(*) FROM decisions");
  s.Step();
  EXPECT_GE(s.ColumnInt(0), 8);
}

// ---------------------------------------------------------------------------------------
// Sessions: shutdown, lost robots, the token.

TEST(VorexdTest, SigtermSaysByeToTheRobotsAndFinishesTheRun) {
  TempDir dir("sigterm");
  Daemon d(dir.path());
  auto robot = Connect(d);
  robot->Hello(HelloFor("robot0"));
  d.process().Signal(SIGTERM);
  const std::optional<wire::ServerMessage> bye = robot->link().Receive(std::chrono::seconds(20));
  ASSERT_TRUE(bye.has_value());
  EXPECT_TRUE(bye->has_bye()) << bye->DebugString();
  EXPECT_EQ(d.process().Wait(), 0) << d.process().Log();
  EXPECT_EQ(IntegrityCheck(d.db()), "ok");
  RunStore store(d.db(), RunStoreOptions{.read_only = true});
  EXPECT_EQ(store.ListRuns().at(0).status, RunStatus::kFinished);
  const std::string log = d.process().Log();
  EXPECT_NE(log.find("shutting down"), std::string::npos) << log;
}

TEST(VorexdTest, ASilentRobotIsDroppedAndTheRoundGoesOnWithoutIt) {
  TempDir dir("lost");
  Daemon d(dir.path(), {"--silence-timeout", "1"});
  const RobotSpec spec;
  auto a = Connect(d);
  auto b = Connect(d);
  a->Hello(HelloFor("alive", "", 2));
  b->Hello(HelloFor("silent", "", 2));
  a->Observe(0.0, {0.0, 0.0, 0.0}, OpenScan(spec));
  b->Observe(0.0, {1.0, 0.0, 0.0}, OpenScan(spec));
  // The sync round waits for "silent", which never asks; after its timeout "alive" is served.
  a->SendGoalRequest(0.0);
  const wire::GoalInfo goal = a->AwaitGoal();
  EXPECT_EQ(goal.step, 1);
  const std::optional<wire::ServerMessage> dropped = b->link().Receive(std::chrono::seconds(20));
  ASSERT_TRUE(dropped.has_value());
  ASSERT_TRUE(dropped->has_error());
  EXPECT_EQ(dropped->error().code(), Error::TIMEOUT);
  EXPECT_EQ(d.Stop(), 0);
}

// ---------------------------------------------------------------------------------------
// Bad input: each gets one clear error and its connection closed; a robot registered before
// keeps being served; nothing stored is lost.

class BadInputTest : public ::testing::Test {
 protected:
  static constexpr const char* kToken = "fleet-secret";

  void SetUp() override {
    daemon_.emplace(dir_.path(),
                    std::vector<std::string>{"--token", kToken, "--hello-timeout", "1"});
    good_ = Connect(*daemon_);
    good_->Hello(HelloFor("good", kToken));
    good_->Observe(0.0, {0.0, 0.0, 0.0}, OpenScan(spec_));
    const wire::GoalInfo first = good_->RequestGoal(0.1);
    EXPECT_EQ(first.step, 1);
  }

  void TearDown() override {
    // Still serving the good robot, and its decisions are all stored.
    good_->Observe(1.0, {0.0, 0.0, 0.0}, OpenScan(spec_));
    const wire::GoalInfo second = good_->RequestGoal(1.1);
    EXPECT_EQ(second.step, 2);
    good_->Bye("done");
    EXPECT_EQ(daemon_->Stop(), 0) << daemon_->process().Log();
    EXPECT_EQ(IntegrityCheck(daemon_->db()), "ok");
    RunStore store(daemon_->db(), RunStoreOptions{.read_only = true});
    const std::optional<RunDetails> run = store.GetRun(store.ListRuns().at(0).id);
    ASSERT_FALSE(run->episodes.empty());
    int good_decisions = 0;
    for (const StoredDecision& d : store.ListDecisions(run->episodes[0].id)) {
      good_decisions += d.robot_name == "good" ? 1 : 0;
    }
    EXPECT_EQ(good_decisions, 2);
  }

  wire::ClientMessage HelloMessage(const std::string& name, const std::string& token = kToken) {
    wire::ClientMessage m;
    *m.mutable_hello() = wire::ToWire(HelloFor(name, token));
    return m;
  }

  wire::ClientMessage ObservationMessage(RobotId robot, Pose2 pose, LaserScan scan) {
    wire::ClientMessage m;
    *m.mutable_observation() = wire::ToWire(wire::ObservationInfo{robot, 0.5, pose, scan});
    return m;
  }

  TempDir dir_{"bad"};
  std::optional<Daemon> daemon_;
  std::unique_ptr<RobotClient> good_;
  RobotSpec spec_;
};

TEST_F(BadInputTest, GarbageBytes) {
  RawConnection c(daemon_->port());
  c.Write(std::string("\x05hello", 6));  // a 5-byte frame that is not a ClientMessage
  c.ExpectErrorAndClose(Error::BAD_FRAME);
}

TEST_F(BadInputTest, AFrameOverTheSizeLimit) {
  RawConnection c(daemon_->port());
  c.Write(wire::EncodeVarint(10 * 1024 * 1024));  // 10 MiB announced, nothing sent
  c.ExpectErrorAndClose(Error::FRAME_TOO_LARGE);
}

TEST_F(BadInputTest, ATruncatedFrame) {
  RawConnection c(daemon_->port());
  const std::string frame = wire::EncodeFrame(HelloMessage("cut"));
  c.Write(std::string_view(frame).substr(0, frame.size() / 2));
  c.ShutdownWrite();
  c.ExpectErrorAndClose(Error::BAD_FRAME);
}

TEST_F(BadInputTest, AnUnknownMessage) {
  RawConnection c(daemon_->port());
  c.Write(wire::ClientMessage());  // an envelope with nothing in it
  c.ExpectErrorAndClose(Error::UNKNOWN_MESSAGE);
}

TEST_F(BadInputTest, AWrongToken) {
  RawConnection c(daemon_->port());
  c.Write(HelloMessage("intruder", "not-the-token"));
  c.ExpectErrorAndClose(Error::BAD_TOKEN);
}

TEST_F(BadInputTest, AMissingToken) {
  RawConnection c(daemon_->port());
  c.Write(HelloMessage("intruder", ""));
  c.ExpectErrorAndClose(Error::BAD_TOKEN);
}

TEST_F(BadInputTest, ASecondHello) {
  RawConnection c(daemon_->port());
  c.Hello(HelloFor("twice", kToken));
  c.Write(HelloMessage("twice"));
  c.ExpectErrorAndClose(Error::ALREADY_REGISTERED);
}

TEST_F(BadInputTest, ANameAlreadyInTheFleet) {
  RawConnection c(daemon_->port());
  c.Write(HelloMessage("good"));
  c.ExpectErrorAndClose(Error::ALREADY_REGISTERED);
}

TEST_F(BadInputTest, ANaNPose) {
  RawConnection c(daemon_->port());
  const wire::WelcomeInfo w = c.Hello(HelloFor("nan", kToken));
  c.Write(ObservationMessage(w.robot, {std::nan(""), 0.0, 0.0}, OpenScan(spec_)));
  c.ExpectErrorAndClose(Error::BAD_VALUE);
}

TEST_F(BadInputTest, AnInfinitePose) {
  RawConnection c(daemon_->port());
  const wire::WelcomeInfo w = c.Hello(HelloFor("inf", kToken));
  c.Write(ObservationMessage(w.robot, {0.0, INFINITY, 0.0}, OpenScan(spec_)));
  c.ExpectErrorAndClose(Error::BAD_VALUE);
}

TEST_F(BadInputTest, AScanOfTheWrongLength) {
  RawConnection c(daemon_->port());
  const wire::WelcomeInfo w = c.Hello(HelloFor("short", kToken));
  LaserScan scan = OpenScan(spec_);
  scan.ranges.pop_back();
  c.Write(ObservationMessage(w.robot, {0.0, 0.0, 0.0}, scan));
  c.ExpectErrorAndClose(Error::BAD_VALUE);
}

TEST_F(BadInputTest, AGoalRequestBeforeRegistering) {
  RawConnection c(daemon_->port());
  wire::ClientMessage m;
  *m.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{RobotId(0), 0.0});
  c.Write(m);
  c.ExpectErrorAndClose(Error::NOT_REGISTERED);
}

TEST_F(BadInputTest, ARobotIdThatIsNotTheSenders) {
  RawConnection c(daemon_->port());
  const wire::WelcomeInfo w = c.Hello(HelloFor("liar", kToken));
  ASSERT_NE(w.robot, RobotId(0));  // "good" is robot 0
  wire::ClientMessage m;
  *m.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{RobotId(0), 0.0});
  c.Write(m);
  c.ExpectErrorAndClose(Error::WRONG_ROBOT);
}

TEST_F(BadInputTest, AClientThatSaysNothing) {
  RawConnection c(daemon_->port());
  c.ExpectErrorAndClose(Error::TIMEOUT);  // --hello-timeout 1
}

// ---------------------------------------------------------------------------------------
// The command line.

TEST(VorexdCommandTest, HelpAndBadFlags) {
  auto [help, code] = RunCommand(std::string(VOREXD) + " --help");
  EXPECT_EQ(code, 0);
  EXPECT_NE(help.find("--listen"), std::string::npos);
  EXPECT_NE(help.find("--token"), std::string::npos);
  EXPECT_EQ(RunCommand(std::string(VOREXD) + " --listen nonsense 2>&1").second, 2);
  const auto [strategy, scode] = RunCommand(std::string(VOREXD) + " --strategy teleport 2>&1");
  EXPECT_EQ(scode, 2);
  EXPECT_NE(strategy.find("teleport"), std::string::npos) << strategy;
}

TEST(VorexdCommandTest, TheOracleIsRefusedFromTheFlagAndFromTheConfigFile) {
  TempDir dir("oracle");
  const std::filesystem::path file = dir.path() / "oracle.yaml";
  std::ofstream(file) << "listen: 127.0.0.1:0\nstrategy: oracle\n";
  for (const std::string& args :
       {std::string(" --listen 127.0.0.1:0 --strategy oracle"), " --config " + file.string()}) {
    const auto [out, code] = RunCommand(std::string(VOREXD) + args + " --db " +
                                        (dir.path() / "runs.db").string() + " 2>&1");
    EXPECT_EQ(code, 2) << args;
    EXPECT_NE(out.find("ground truth"), std::string::npos) << out;
    EXPECT_NE(out.find("vorex eval"), std::string::npos) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "runs.db"));
}

TEST(VorexdCommandTest, ThePlannerOracleAndTheWallPeekAreRefusedWithOrWithoutParameters) {
  TempDir dir("planner");
  for (const std::string strategy : {"planner", "planner:rounds=1", "peek", "peek:band=2"}) {
    const auto [out, code] =
        RunCommand(std::string(VOREXD) + " --listen 127.0.0.1:0 --strategy " + strategy + " --db " +
                   (dir.path() / "runs.db").string() + " 2>&1");
    EXPECT_EQ(code, 2) << strategy;
    EXPECT_NE(out.find(strategy + ": it sees the ground truth"), std::string::npos) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "runs.db"));
}

TEST(VorexdCommandTest, ABadConfigFileNamesTheKey) {
  TempDir dir("config");
  const std::filesystem::path file = dir.path() / "bad.yaml";
  std::ofstream(file) << "listen: 127.0.0.1:0\nlimits:\n  max_robotz: 3\n";
  const auto [out, code] = RunCommand(std::string(VOREXD) + " --config " + file.string() + " 2>&1");
  EXPECT_EQ(code, 2);
  EXPECT_NE(out.find("max_robotz"), std::string::npos) << out;
}

TEST(VorexdCommandTest, TheReliabilityLimitsAreValidated) {
  TempDir dir("limits-config");
  const std::pair<std::string, std::string> cases[] = {
      {"limits:\n  max_pending_connections: 0\n", "limits.max_pending_connections"},
      {"limits:\n  max_queued_bytes_per_robot: 10\n", "limits.max_queued_bytes_per_robot"},
      {"limits:\n  first_round_timeout_s: -1\n", "limits.first_round_timeout_s"},
      {"limits:\n  auth_failures_before_backoff: 0\n", "limits.auth_failures_before_backoff"},
      {"limits:\n  auth_backoff_s: 10\n  auth_backoff_max_s: 5\n", "limits.auth_backoff_max_s"},
      {"map:\n  min_resolution: 0.5\n", "map.resolution"},
      {"map:\n  max_resolution: 0.0001\n", "map.max_resolution"},
      {"storage:\n  busy_timeout_ms: -1\n", "storage.busy_timeout_ms"},
      {"storage:\n  busy_timeot_ms: 5\n", "busy_timeot_ms"},
      {"storage:\n  keep_runs: -1\n", "storage.keep_runs"},
      {"storage:\n  max_age_days: 0\n", "storage.max_age_days"},
      {"alignment_confirmations: 0\n", "alignment_confirmations"},
      {"alignment_confirmations: 2.5\n", "alignment_confirmations"},
      {"alignment_witnesses: -1\n", "alignment_witnesses"},
      {"alignment_witnesses: 101\n", "alignment_witnesses"},
  };
  for (const auto& [yaml, key] : cases) {
    const std::string file = ConfigFile(dir.path(), "listen: 127.0.0.1:0\n" + yaml);
    const auto [out, code] = RunCommand(std::string(VOREXD) + " --config " + file + " 2>&1");
    EXPECT_EQ(code, 2) << yaml;
    EXPECT_NE(out.find(key), std::string::npos) << yaml << out;
  }
}

TEST(VorexdCommandTest, TheShippedConfigLoads) {
  TempDir dir("shipped");
  const std::string source = std::getenv("VOREX_SOURCE_DIR");
  Daemon d(dir.path(), {"--config", source + "/deploy/vorexd.yaml"});
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

// ---------------------------------------------------------------------------------------
// Reliability from outside (issue 9).

// storage.keep_runs: at start the daemon deletes the ended runs beyond the newest N (before it
// creates its own run), and says so in its log.
TEST(VorexdStorageTest, RetentionAtStartKeepsTheNewestEndedRuns) {
  TempDir dir("retention");
  const std::string db = (std::filesystem::path(dir.path()) / "vorex.db").string();
  {
    RunStore store(db);
    for (int i = 0; i < 3; ++i) store.FinishRun(store.CreateRun({"cost", "hall", "{}", ""}));
  }
  Daemon d(dir.path(), {"--config", ConfigFile(dir.path(), "storage:\n  keep_runs: 1\n")});
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  EXPECT_NE(d.process().Log().find("retention deleted 2 run(s)"), std::string::npos)
      << d.process().Log();
  RunStore store(db, RunStoreOptions{.read_only = true});
  const std::vector<StoredRun> runs = store.ListRuns();
  ASSERT_EQ(runs.size(), 2u) << "the newest stored run and the daemon's own";
}

// A database another process owns, or a corrupt file, is a start-up error: exit 2, one line.
TEST(VorexdStorageTest, ADatabaseItCannotOwnIsAStartUpError) {
  TempDir dir("owned");
  Daemon first(dir.path());
  const auto [out, code] = RunCommand(std::string(VOREXD) + " --listen 127.0.0.1:0 --no-dds --db " +
                                      first.db().string() + " 2>&1");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("in use by process"), std::string::npos) << out;
  EXPECT_EQ(first.Stop(), 0) << first.process().Log();
}

// Another process holds the database's write lock (a second sqlite connection in BEGIN
// EXCLUSIVE): the robot is told STORAGE_UNAVAILABLE (at once, not after 5 s per write), keeps
// its connection, and gets its goal once the lock is gone; SIGTERM then exits 0.
TEST(VorexdStorageTest, ALockedDatabaseDelaysTheGoalUntilItCanBeStored) {
  TempDir dir("locked");
  Daemon d(dir.path(), {"--config", ConfigFile(dir.path(), "storage:\n  busy_timeout_ms: 50\n")});
  RawConnection c(d.port());
  const wire::WelcomeInfo w = c.Hello(HelloFor("robot0", "", 1));
  const RobotSpec spec;
  c.Write(ObservationMessage(w.robot, 0.0, OpenScan(spec)));
  std::optional<Database> locker(std::in_place, d.db());
  locker->Execute("BEGIN EXCLUSIVE");
  c.Write(RequestMessage(w.robot, 0.1));
  const std::optional<wire::ServerMessage> refused = c.Read();
  ASSERT_TRUE(refused.has_value());
  ASSERT_TRUE(refused->has_error()) << refused->DebugString();
  EXPECT_EQ(refused->error().code(), Error::STORAGE_UNAVAILABLE) << refused->error().message();
  locker->Execute("ROLLBACK");
  locker.reset();
  c.Write(RequestMessage(w.robot, 0.2));
  const std::optional<wire::ServerMessage> goal = c.Read();
  ASSERT_TRUE(goal.has_value());
  ASSERT_TRUE(goal->has_goal()) << goal->DebugString();
  EXPECT_EQ(goal->goal().step(), 1u);
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  RunStore store(d.db(), RunStoreOptions{.read_only = true});
  const std::vector<StoredRun> runs = store.ListRuns();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].status, RunStatus::kFinished);
  const std::optional<RunDetails> run = store.GetRun(runs[0].id);
  ASSERT_EQ(run->episodes.size(), 1u);
  EXPECT_NE(run->episodes[0].status, EpisodeStatus::kRunning);
  const std::vector<StoredDecision> stored = store.ListDecisions(run->episodes[0].id);
  ASSERT_EQ(stored.size(), 1u) << "the one goal sent, stored once";
  EXPECT_EQ(stored[0].step, 1);
}

// The bundled client rides out a briefly locked database: its goal request is refused with
// STORAGE_UNAVAILABLE, it asks again after a pause, and gets the goal once the lock is gone.
TEST(VorexdStorageTest, TheBundledClientAsksAgainWhileStorageIsUnavailable) {
  TempDir dir("locked-client");
  Daemon d(dir.path(), {"--config", ConfigFile(dir.path(), "storage:\n  busy_timeout_ms: 50\n")});
  std::unique_ptr<RobotClient> robot = Connect(d);
  robot->Hello(HelloFor("robot0", "", 1));
  robot->Observe(0.0, {0.0, 0.0, 0.0}, OpenScan(RobotSpec{}));
  std::optional<Database> locker(std::in_place, d.db());
  locker->Execute("BEGIN EXCLUSIVE");
  std::thread unlock([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    locker->Execute("ROLLBACK");
    locker.reset();
  });
  wire::GoalInfo goal;
  EXPECT_NO_THROW(goal = robot->RequestGoal(0.1));
  unlock.join();
  EXPECT_EQ(goal.step, 1);
  robot->Bye("done");
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
  RunStore store(d.db(), RunStoreOptions{.read_only = true});
  const std::optional<RunDetails> run = store.GetRun(store.ListRuns().at(0).id);
  ASSERT_EQ(run->episodes.size(), 1u);
  EXPECT_EQ(store.ListDecisions(run->episodes[0].id).size(), 1u);
}

// SIGTERM while the database is still locked: the exit code and the log say what was not
// stored; nothing stored before is lost.
TEST(VorexdStorageTest, SigtermWhileTheDatabaseIsLockedSaysWhatItCouldNotStore) {
  TempDir dir("locked-exit");
  Daemon d(dir.path(), {"--config", ConfigFile(dir.path(), "storage:\n  busy_timeout_ms: 50\n")});
  {
    RawConnection c(d.port());
    c.Hello(HelloFor("robot0"));
    Database locker(d.db());
    locker.Execute("BEGIN EXCLUSIVE");
    d.process().Signal(SIGTERM);
    EXPECT_EQ(d.process().Wait(), 1);
    locker.Execute("ROLLBACK");
  }
  const std::string log = d.process().Log();
  EXPECT_NE(log.find("could not store"), std::string::npos) << log;
  EXPECT_NE(log.find("the end of run"), std::string::npos) << log;
  EXPECT_NE(log.find("the end of episode"), std::string::npos) << log;
  EXPECT_EQ(IntegrityCheck(d.db()), "ok");
}

// A registered robot that floods observations without asking for goals gets one QUEUE_FULL,
// is dropped, and the memory its observations held is given back.
TEST(VorexdLimitsTest, AFloodOfQueuedObservationsIsCutOffAndItsMemoryReleased) {
  TempDir dir("flood");
  Daemon d(
      dir.path(),
      {"--config", ConfigFile(dir.path(), "limits:\n  max_queued_bytes_per_robot: 4194304\n")});
  RobotSpec spec;
  spec.lidar.beams = 16000;  // about 64 KB per Observation
  {
    RawConnection warmup(d.port());
    wire::HelloInfo h = HelloFor("warmup", "", 1);
    h.spec = spec;
    warmup.Hello(h);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const int64_t before = ResidentBytes(d.process().pid());
  ASSERT_GT(before, 0);
  RawConnection c(d.port());
  wire::HelloInfo hello = HelloFor("flood", "", 2);  // a second robot that never comes
  hello.spec = spec;
  const wire::WelcomeInfo w = c.Hello(hello);
  const wire::ClientMessage obs = ObservationMessage(w.robot, 0.0, OpenScan(spec));
  int sent = 0;
  // 128 MB if nothing stopped it; the writing stops once the server has answered.
  while (sent < 2000 && !c.Readable() && c.TryWrite(obs)) ++sent;
  const std::optional<wire::ServerMessage> error = c.Read();
  ASSERT_TRUE(error.has_value()) << "sent " << sent;
  ASSERT_TRUE(error->has_error()) << error->DebugString();
  EXPECT_EQ(error->error().code(), Error::QUEUE_FULL) << error->error().message();
  EXPECT_NE(error->error().message().find("max_queued_bytes_per_robot"), std::string::npos);
  EXPECT_FALSE(c.Read().has_value()) << "the connection is closed";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int64_t after = ResidentBytes(d.process().pid());
  RecordProperty("observations_sent", sent);
  RecordProperty("rss_before_bytes", std::to_string(before));
  RecordProperty("rss_after_bytes", std::to_string(after));
  // Loose: the 4 MiB bound plus allocator slack, far below the 128 MB sent.
  EXPECT_LT(after - before, 48ll * 1024 * 1024) << "before " << before << ", after " << after;
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

// Connections that never say Hello have their own budget: they never keep a robot out.
TEST(VorexdLimitsTest, IdleConnectionsDoNotLockARobotOut) {
  TempDir dir("idle");
  Daemon d(
      dir.path(),
      {"--hello-timeout", "60", "--config",
       ConfigFile(dir.path(), "limits:\n  max_connections: 8\n  max_pending_connections: 4\n")});
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int k = 0; k < 20; ++k) idle.push_back(std::make_unique<RawConnection>(d.port()));
  RawConnection robot(d.port());
  const wire::WelcomeInfo w = robot.Hello(HelloFor("legit"));
  EXPECT_EQ(w.robot, RobotId(0));
  // The oldest idle connection was closed to make room, with a reason.
  const std::optional<wire::ServerMessage> first = idle.front()->Read();
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(first->has_error());
  EXPECT_EQ(first->error().code(), Error::TIMEOUT);
  EXPECT_NE(first->error().message().find("max_pending_connections"), std::string::npos);
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

// Out of file descriptors: the accept loop pauses instead of spinning, logs rarely, and
// serves again once descriptors are free.
TEST(VorexdLimitsTest, RunningOutOfFileDescriptorsDoesNotSpinTheAcceptLoop) {
  TempDir dir("emfile");
  constexpr int kMaxOpenFiles = 48;
  Daemon d(dir.path(),
           {"--hello-timeout", "60", "--config",
            ConfigFile(dir.path(), "limits:\n  max_pending_connections: 1000\n")},
           "vorex.db", kMaxOpenFiles);
  const int open_at_start = static_cast<int>(std::distance(
      std::filesystem::directory_iterator("/proc/" + std::to_string(d.process().pid()) + "/fd"),
      std::filesystem::directory_iterator{}));
  ASSERT_LT(open_at_start, kMaxOpenFiles - 4);
  std::vector<std::unique_ptr<RawConnection>> hogs;
  for (int k = 0; k < kMaxOpenFiles - open_at_start + 8; ++k) {
    hogs.push_back(std::make_unique<RawConnection>(d.port()));
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const auto count_lines = [&](const std::string& what) {
    const std::string log = d.process().Log();
    int n = 0;
    for (size_t at = log.find(what); at != std::string::npos; at = log.find(what, at + 1)) ++n;
    return n;
  };
  const int accept_lines = count_lines("accept:");
  RecordProperty("open_fds_at_start", open_at_start);
  RecordProperty("accept_log_lines", accept_lines);
  EXPECT_GE(accept_lines, 1) << "the shortage is logged";
  EXPECT_LE(accept_lines, 3) << "and rate-limited";
  hogs.clear();
  RawConnection robot(d.port());
  EXPECT_EQ(robot.Hello(HelloFor("after")).robot, RobotId(0));
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

// --listen on a non-loopback address without a token: a warning on stderr at start.
TEST(VorexdCommandTest, ListeningBeyondLoopbackWithoutATokenWarns) {
  TempDir dir("open");
  const auto start = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"--listen", "0.0.0.0:0", "--no-dds", "--db",
                                     (dir.path() / "vorex.db").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    static int n = 0;
    testing::ChildProcess p(VOREXD, args, dir.path() / ("open-" + std::to_string(++n) + ".log"));
    const std::optional<std::string> line = p.ReadLine(std::chrono::seconds(60));
    EXPECT_TRUE(line && line->rfind("listening tcp://0.0.0.0:", 0) == 0) << p.Log();
    p.Signal(SIGTERM);
    EXPECT_EQ(p.Wait(), 0) << p.Log();
    return p.Log();
  };
  const std::string open = start({});
  EXPECT_NE(open.find("warning"), std::string::npos) << open;
  EXPECT_NE(open.find("not a loopback address"), std::string::npos) << open;
  EXPECT_NE(open.find("--token"), std::string::npos) << open;
  const std::string with_token = start({"--token", "s3cret"});
  EXPECT_EQ(with_token.find("not a loopback address"), std::string::npos) << with_token;
}

// A first robot that claims an impossible fleet is refused; one that announces robots that
// never come holds the first round up for first_round_timeout_s at most.
TEST(VorexdLimitsTest, AFleetSizeThatDoesNotArriveStallsTheFirstRoundOnlyForItsTimeout) {
  TempDir dir("fleet-size");
  Daemon d(dir.path(),
           {"--config", ConfigFile(dir.path(), "limits:\n  first_round_timeout_s: 1\n")});
  {
    RawConnection liar(d.port());
    liar.Write(HelloMessage(HelloFor("liar", "", 4294967295u)));
    liar.ExpectErrorAndClose(Error::BAD_VALUE);
  }
  auto robot = Connect(d);
  robot->Hello(HelloFor("robot0", "", 8));
  robot->Observe(0.0, {0.0, 0.0, 0.0}, OpenScan(RobotSpec()));
  EXPECT_EQ(robot->RequestGoal(0.1).step, 1);
  EXPECT_EQ(d.Stop(), 0) << d.process().Log();
}

}  // namespace
}  // namespace vorex
