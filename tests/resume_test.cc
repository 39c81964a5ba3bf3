// A daemon killed mid-episode and restarted on its database resumes the episode (issue 12):
// the fleet (`vorex fleet --reconnect`) reconnects, the episode reaches the target coverage in
// the same run and episode, and every decision answered, before the kill or after, is stored
// exactly once.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <thread>

#include "storage/run_store.h"
#include "tests/daemon_process.h"

namespace vorex {
namespace {

using testing::ChildProcess;
using testing::Daemon;
using testing::TempDir;

int64_t CountDecisions(const std::filesystem::path& db) {
  if (!std::filesystem::exists(db)) return 0;
  RunStore store(db, RunStoreOptions{.read_only = true});
  Statement s = store.database().Prepare("SELECT count(*) FROM decisions");
  s.Step();
  return s.ColumnInt(0);
}

// Four robots on the hall; the daemon is killed with SIGKILL after a seeded random number of
// decisions (rounds 2 to 6) and started again on the same port and file.
TEST(ResumeTest, AFleetGoesOnInTheSameEpisodeAfterTheDaemonIsKilledAndRestarted) {
  TempDir dir("resume");
  std::mt19937 rng(20261225);
  const int kill_after = 4 * std::uniform_int_distribution<int>(2, 6)(rng);
  std::optional<Daemon> first(std::in_place, dir.path(), std::vector<std::string>{});
  const std::string port = std::to_string(first->port());
  const std::filesystem::path db = first->db();
  ChildProcess fleet(VOREX_CLI,
                     {"fleet", "--server", first->url(), "--world", "hall", "--robots", "4",
                      "--seed", "5", "--reconnect", "60", "--json"},
                     dir.path() / "fleet.log");
  int64_t before_kill = 0;
  for (int i = 0; i < 2000 && before_kill < kill_after; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    before_kill = CountDecisions(db);
  }
  ASSERT_GE(before_kill, kill_after) << "the fleet did not get going:\n" << fleet.Log();
  first->process().Signal(SIGKILL);
  ASSERT_EQ(first->process().Wait(), 128 + SIGKILL);
  first.reset();
  const int64_t at_kill = CountDecisions(db);

  Daemon second(dir.path(), {"--listen", "127.0.0.1:" + port});
  const std::optional<std::string> line = fleet.ReadLine(std::chrono::seconds(240));
  ASSERT_TRUE(line) << "the fleet did not finish:\n" << fleet.Log() << second.process().Log();
  ASSERT_EQ(fleet.Wait(), 0) << fleet.Log();
  const nlohmann::json result = nlohmann::json::parse(*line);
  EXPECT_TRUE(result["success"].get<bool>()) << *line;
  EXPECT_GE(result["server"]["reconnects"].get<int>(), 1) << *line;
  EXPECT_EQ(second.Stop(), 0);
  const std::string log = second.process().Log();
  EXPECT_NE(log.find("resumed from its checkpoint"), std::string::npos) << log;

  RunStore store(db, RunStoreOptions{.read_only = true});
  const std::vector<StoredRun> runs = store.ListRuns();
  ASSERT_EQ(runs.size(), 1u) << "the restarted daemon goes on with the killed one's run";
  EXPECT_EQ(runs[0].status, RunStatus::kFinished);
  const std::optional<RunDetails> details = store.GetRun(runs[0].id);
  ASSERT_EQ(details->episodes.size(), 1u);
  const StoredEpisode& episode = details->episodes[0];
  EXPECT_EQ(result["server"]["episode"].get<int64_t>(), episode.id.value);
  EXPECT_EQ(episode.status, EpisodeStatus::kSuccess);
  EXPECT_EQ(store.database().QueryInt("SELECT count(*) FROM episode_checkpoints"), 0)
      << "the ended episode's checkpoint is gone";

  // Every robot's goals are steps 1, 2, 3 ... each stored once, before and after the kill.
  const std::vector<StoredDecision> decisions = store.ListDecisions(episode.id);
  EXPECT_GT(static_cast<int64_t>(decisions.size()), at_kill) << "decisions after the restart";
  std::map<int, std::vector<int>> steps;
  for (const StoredDecision& d : decisions) steps[d.robot_index].push_back(d.step);
  EXPECT_EQ(steps.size(), 4u);
  for (const auto& [robot, s] : steps) {
    for (size_t k = 0; k < s.size(); ++k) {
      EXPECT_EQ(s[k], static_cast<int>(k) + 1) << "robot " << robot << ", decision " << k;
    }
  }
  EXPECT_EQ(store.ListRobots(episode.id).size(), 4u);
}

// A daemon told not to resume (--resume-grace 0), or whose robots do not come back within
// the grace, marks the episode interrupted: nothing waits for ever.
TEST(ResumeTest, AnEpisodeWhoseRobotsDoNotComeBackIsInterruptedAfterTheGrace) {
  TempDir dir("resume-grace");
  std::filesystem::path db;
  {
    Daemon first(dir.path());
    db = first.db();
    ChildProcess fleet(
        VOREX_CLI,
        {"fleet", "--server", first.url(), "--world", "hall", "--robots", "2", "--seed", "3"},
        dir.path() / "fleet.log");
    for (int i = 0; i < 2000 && CountDecisions(db) < 4; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_GE(CountDecisions(db), 4);
    first.process().Signal(SIGKILL);
    first.process().Wait();
    EXPECT_NE(fleet.Wait(), 0) << "without --reconnect the fleet ends with the link";
  }
  {
    Daemon second(dir.path(), {"--resume-grace", "1"});
    const std::string log_line = "lost (disconnected, not back within";
    for (int i = 0; i < 300 && second.process().Log().find(log_line) == std::string::npos; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_NE(second.process().Log().find(log_line), std::string::npos) << second.process().Log();
    EXPECT_EQ(second.Stop(), 0);
  }
  RunStore store(db, RunStoreOptions{.read_only = true});
  const std::vector<StoredRun> runs = store.ListRuns();
  ASSERT_EQ(runs.size(), 1u);
  const std::optional<RunDetails> details = store.GetRun(runs[0].id);
  ASSERT_EQ(details->episodes.size(), 1u);
  EXPECT_EQ(details->episodes[0].status, EpisodeStatus::kInterrupted);
  EXPECT_EQ(store.database().QueryInt("SELECT count(*) FROM episode_checkpoints"), 0);
}

}  // namespace
}  // namespace vorex
