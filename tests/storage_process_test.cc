// The database as processes share it: a second vorexd on a file a live one owns, `vorex runs`
// beside a live daemon, `vorex runs show` on what a crash leaves, `vorex runs prune`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "storage/run_store.h"
#include "tests/daemon_process.h"

namespace vorex {
namespace {

using testing::ChildProcess;
using testing::Daemon;
using ::testing::HasSubstr;
using testing::RunCommand;
using testing::TempDir;

// `vorex ARGS`, stderr folded into the output.
std::pair<std::string, int> Vorex(const std::string& args) {
  return RunCommand(std::string(VOREX_CLI) + " " + args + " 2>&1");
}

std::string Quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

TEST(TwoDaemonsTest, ASecondVorexdOnTheSameDatabaseRefusesToStartAndLeavesTheFirstAlone) {
  TempDir dir("two-daemons");
  Daemon first(dir.path());
  const pid_t first_pid = first.process().pid();
  {
    RunStore reader(first.db(), {.read_only = true});
    ASSERT_EQ(reader.ListRuns().size(), 1u);
  }

  ChildProcess second(VOREXD, {"--listen", "127.0.0.1:0", "--db", first.db().string(), "--no-dds"},
                      dir.path() / "second.log");
  const std::optional<std::string> line = second.ReadLine(std::chrono::seconds(60));
  EXPECT_EQ(line, std::nullopt) << "the second daemon started: " << line.value_or("");
  // vorexd reports storage errors at start with exit code 1.
  EXPECT_NE(second.Wait(), 0);
  EXPECT_THAT(second.Log(), HasSubstr(first.db().string()));
  EXPECT_THAT(second.Log(), HasSubstr("in use by process " + std::to_string(first_pid)));

  // The first daemon's run is untouched (not marked interrupted), and it still answers.
  {
    RunStore reader(first.db(), {.read_only = true});
    const std::vector<StoredRun> runs = reader.ListRuns();
    ASSERT_EQ(runs.size(), 1u);
    EXPECT_EQ(runs[0].status, RunStatus::kRunning);
  }
  const auto [out, code] =
      Vorex("fleet --server " + first.url() + " --world hall --seed 3 --max-steps 2 --json");
  EXPECT_EQ(code, 0) << out;
  EXPECT_EQ(first.Stop(), 0) << first.process().Log();
  RunStore reader(first.db(), {.read_only = true});
  const auto details = reader.GetRun(reader.ListRuns().at(0).id);
  EXPECT_EQ(details->run.status, RunStatus::kFinished);
  ASSERT_EQ(details->episodes.size(), 1u);
  EXPECT_GT(reader.ListDecisions(details->episodes[0].id).size(), 0u);
}

TEST(TwoDaemonsTest, RunsCommandsBesideALiveDaemon) {
  TempDir dir("runs-beside");
  Daemon daemon(dir.path());
  const std::string db = daemon.db().string();
  const pid_t pid = daemon.process().pid();

  const auto [list, list_code] = Vorex("runs list --json --db " + db);
  EXPECT_EQ(list_code, 0) << list;
  EXPECT_EQ(nlohmann::json::parse(list)["status"], "running");
  EXPECT_EQ(Vorex("runs show 1 --db " + db).second, 0);
  // Pruning writes: refused while the daemon owns the file, naming it; a dry run only reads.
  const auto [pruned, prune_code] = Vorex("runs prune --keep 0 --db " + db);
  EXPECT_EQ(prune_code, 1) << pruned;
  EXPECT_THAT(pruned, HasSubstr(Quoted(db)));
  EXPECT_THAT(pruned, HasSubstr("in use by process " + std::to_string(pid)));
  const auto [dry, dry_code] = Vorex("runs prune --keep 0 --dry-run --json --db " + db);
  EXPECT_EQ(dry_code, 0) << dry;
  EXPECT_EQ(nlohmann::json::parse(dry)["runs"].size(), 0u) << "a running run is never pruned";
  // `vorex sim --db` on the daemon's file is a second writer too.
  const auto [sim, sim_code] = Vorex("sim --world hall --max-steps 2 --db " + db);
  EXPECT_NE(sim_code, 0) << sim;
  EXPECT_THAT(sim, HasSubstr("in use by process " + std::to_string(pid)));
  EXPECT_EQ(daemon.Stop(), 0) << daemon.process().Log();
}

// A file as a crash leaves it: run 1 holds an episode interrupted after decisions only (steps,
// no other totals), one interrupted with step metrics (steps and coverage), one interrupted
// before anything happened (no totals at all) and a real robot's finished episode (no true
// coverage).
void WriteCrashedRun(const std::filesystem::path& path) {
  RunStore store(path);
  const RunId run = store.CreateRun({.strategy = "cost", .world = "live"});
  const EpisodeId decisions_only = store.BeginEpisode(run, 0, 1);
  store.AddRobot(decisions_only, 0, "robot0", RobotSpec{});
  store.RecordDecision(
      {.episode = decisions_only, .robot_index = 0, .step = 3, .pose = {1, 2, 0}, .target = {}});
  store.InterruptEpisode(decisions_only);
  const EpisodeId metrics = store.BeginEpisode(run, 1, 2);
  store.RecordStepMetrics(metrics, {.step = 4, .coverage = 0.25, .explored_m2 = 12});
  store.InterruptEpisode(metrics);
  const EpisodeId empty = store.BeginEpisode(run, 2, 3);
  store.InterruptEpisode(empty);
  const EpisodeId real = store.BeginEpisode(run, 3, 4);
  store.EndEpisode(real, {.status = EpisodeStatus::kStalled,
                          .steps = 9,
                          .time_s = 40,
                          .coverage = 0.5,
                          .overlap = 0.1,
                          .path_m = 12});
  store.FinishRun(run, RunStatus::kInterrupted);
}

TEST(RunsShowTest, ShowsARunWithInterruptedEpisodesThatHaveSomeOrNoTotals) {
  TempDir dir("runs-show");
  const std::filesystem::path db = dir.path() / "crashed.db";
  WriteCrashedRun(db);

  const auto [text, code] = Vorex("runs show 1 --db " + db.string());
  ASSERT_EQ(code, 0) << text;
  EXPECT_THAT(text, HasSubstr("episode 0 (seed 1): interrupted, 3 steps\n"));
  EXPECT_THAT(text, HasSubstr("episode 1 (seed 2): interrupted, 4 steps, coverage 25.0%\n"));
  EXPECT_THAT(text, HasSubstr("episode 2 (seed 3): interrupted\n"));
  EXPECT_THAT(text, HasSubstr("episode 3 (seed 4): stalled, 9 steps, 40.0 s, coverage 50.0%, "
                              "overlap 10.0%, path 12.0 m\n"));
  EXPECT_THAT(text, HasSubstr("robot0: goals 1 in_progress 1"));

  const auto [json_text, json_code] = Vorex("runs show 1 --json --db " + db.string());
  ASSERT_EQ(json_code, 0) << json_text;
  const auto j = nlohmann::json::parse(json_text);
  EXPECT_EQ(j["status"], "interrupted");
  ASSERT_EQ(j["episodes"].size(), 4u);
  EXPECT_EQ(j["episodes"][0]["steps"], 3);
  EXPECT_TRUE(j["episodes"][0]["time_s"].is_null());
  EXPECT_TRUE(j["episodes"][0]["coverage"].is_null());
  EXPECT_EQ(j["episodes"][1]["coverage"], 0.25);
  EXPECT_TRUE(j["episodes"][2]["steps"].is_null());
  EXPECT_EQ(j["episodes"][3]["status"], "stalled");
  EXPECT_TRUE(j["episodes"][3]["true_coverage"].is_null());
}

// Three finished runs by `vorex sim`, then prune them from the command line.
TEST(RunsPruneTest, PrunesFromTheCommandLine) {
  TempDir dir("runs-prune");
  const std::string db = (dir.path() / "runs.db").string();
  for (int seed = 1; seed <= 3; ++seed) {
    ASSERT_EQ(Vorex("sim --world hall --strategy nearest --max-steps 2 --seed " +
                    std::to_string(seed) + " --db " + db)
                  .second,
              0);
  }
  const auto [dry, dry_code] = Vorex("runs prune --keep 1 --dry-run --json --db " + db);
  ASSERT_EQ(dry_code, 0) << dry;
  const auto d = nlohmann::json::parse(dry);
  EXPECT_EQ(d["dry_run"], true);
  EXPECT_EQ(d["runs"], nlohmann::json::array({1, 2}));
  EXPECT_EQ(d["episodes"], 2);
  EXPECT_GT(d["decisions"].get<int>(), 0);

  // Nothing ended more than a day ago: --older-than keeps them all.
  const auto [young, young_code] = Vorex("runs prune --keep 1 --older-than 1 --db " + db);
  EXPECT_EQ(young_code, 0) << young;
  EXPECT_THAT(young, HasSubstr("deleted 0 run(s)"));

  const auto [done, done_code] = Vorex("runs prune --keep 1 --db " + db);
  EXPECT_EQ(done_code, 0) << done;
  EXPECT_THAT(done, HasSubstr("deleted 2 run(s) (1, 2)"));
  const auto [list, list_code] = Vorex("runs list --json --db " + db);
  ASSERT_EQ(list_code, 0);
  EXPECT_EQ(nlohmann::json::parse(list)["id"], 3);
  const auto [vacuumed, vacuum_code] = Vorex("runs prune --keep 0 --vacuum --json --db " + db);
  EXPECT_EQ(vacuum_code, 0) << vacuumed;
  const auto v = nlohmann::json::parse(vacuumed);
  EXPECT_EQ(v["runs"], nlohmann::json::array({3}));
  EXPECT_LT(v["file_bytes_after"].get<int64_t>(), v["file_bytes_before"].get<int64_t>());

  // Bad input: one clear error, exit code 2.
  const auto [none, none_code] = Vorex("runs prune --db " + db);
  EXPECT_EQ(none_code, 2);
  EXPECT_THAT(none, HasSubstr("--keep N and/or --older-than DAYS"));
  EXPECT_EQ(Vorex("runs prune --keep -1 --db " + db).second, 2);
  EXPECT_EQ(Vorex("runs prune --older-than soon --db " + db).second, 2);
  const auto [missing, missing_code] = Vorex("runs prune --keep 1 --db " + db + ".missing");
  EXPECT_EQ(missing_code, 2);
  EXPECT_THAT(missing, HasSubstr("no such file"));
  EXPECT_FALSE(std::filesystem::exists(db + ".missing"));
  const auto [help, help_code] = Vorex("runs prune --help");
  EXPECT_EQ(help_code, 0);
  EXPECT_THAT(help, HasSubstr("--older-than"));
  EXPECT_THAT(help, HasSubstr("--dry-run"));
}

}  // namespace
}  // namespace vorex
