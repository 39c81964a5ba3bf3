// The `vorex` command as a user runs it: flags, exit codes, JSON output.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/daemon_process.h"

namespace {

struct Output {
  int exit_code = -1;
  std::string out;  // stdout
};

// Runs `vorex ARGS` with stderr discarded.
Output RunVorex(const std::string& args) {
  const std::string cmd = std::string(VOREX_CLI) + " " + args + " 2>/dev/null";
  Output result;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

TEST(CliTest, HelpExitsZeroOnEveryCommand) {
  for (const char* cmd : {"--help", "sim --help", "eval --help", "train --help", "tune --help",
                          "fleet --help", "runs --help", "export --help"}) {
    const Output o = RunVorex(cmd);
    EXPECT_EQ(o.exit_code, 0) << cmd;
    EXPECT_NE(o.out.find("--"), std::string::npos) << cmd;
  }
}

TEST(CliTest, BadFlagValuesExitTwo) {
  for (const char* args :
       {"sim --robots 0", "sim --robots abc", "sim --world nowhere", "sim --strategy magic",
        "sim --schedule sometimes", "sim --world /nonexistent/map.yaml",
        "eval --strategies nearest,bogus", "frobnicate", "train --algo vrptrx",
        "tune --w-gain 0.2,abc", "tune --worlds nowhere", "sim --strategy utility:w_speed=1",
        "export", "export 1 --db /nonexistent/r.db --html r.html", "export 1 --episode -1",
        "sim --strategy planner:bogus=2", "eval --strategies oracle:rounds=1"}) {
    EXPECT_EQ(RunVorex(args).exit_code, 2) << args;
  }
}

// A short vrptr training run writes its checkpoint, its actor and its curve, and the actor is
// a strategy `vorex sim` can use.
TEST(CliTest, TrainVrptrWritesACheckpointTheSimulatorCanUse) {
  const std::string dir =
      std::string(::testing::TempDir()) + "vorex_cli_vrptr_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const Output train = RunVorex(
      "train --algo vrptr --world office --episodes 4 --jobs 2 -q --out " + dir + "/v.ckpt");
  ASSERT_EQ(train.exit_code, 0);
  EXPECT_NE(train.out.find("trained vrptr for 4 episodes"), std::string::npos) << train.out;
  EXPECT_TRUE(std::filesystem::exists(dir + "/v.ckpt"));
  std::ifstream csv(dir + "/v.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 5);  // header + 4 episodes
  const Output sim =
      RunVorex("sim --world office --seed 3 --json --strategy vrptr --policy " + dir + "/v.pt");
  ASSERT_EQ(sim.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(sim.out).at("strategy"), "vrptr");
  EXPECT_EQ(RunVorex("sim --world office --strategy vrptr --policy " + dir + "/v.csv").exit_code,
            2);
  std::filesystem::remove_all(dir);
}

TEST(CliTest, TuneRanksUtilityWeightsAndNamesTheBest) {
  const Output o = RunVorex(
      "tune --worlds office --seeds 1 --w-gain 0.4 --w-distance 0.2,0.6 --w-overlap 0 --jobs 1");
  ASSERT_EQ(o.exit_code, 0);
  EXPECT_NE(o.out.find("best: utility:w_gain=0.4:w_distance="), std::string::npos) << o.out;
  const Output json =
      RunVorex("tune --worlds office --seeds 1 --w-gain 0.4 --w-distance 0.6 --w-overlap 0 --json");
  ASSERT_EQ(json.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(json.out).at("episodes"), 1);
}

TEST(CliTest, EvalCompareGivesPairedDifferencesAndTimesOverTheOracle) {
  const std::string args =
      "eval --worlds office --strategies nearest,oracle --seeds 2 --jobs 1 --compare "
      "nearest,oracle";
  const Output o = RunVorex(args + " --json");
  ASSERT_EQ(o.exit_code, 0);
  std::istringstream lines(o.out);
  std::string line;
  std::vector<nlohmann::json> rows, compares;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::json::parse(line);
    (j.contains("compare") ? compares : rows).push_back(j);
  }
  ASSERT_EQ(rows.size(), 2u);
  ASSERT_EQ(compares.size(), 1u);
  EXPECT_EQ(rows[1]["strategy"], "oracle");
  EXPECT_DOUBLE_EQ(rows[1]["time_oracle_ratio"].get<double>(), 1.0);
  EXPECT_GT(rows[0]["time_oracle_ratio"].get<double>(), 0.0);
  const nlohmann::json& c = compares[0];
  EXPECT_EQ(c["world"], "office");
  EXPECT_EQ(c["compare"], nlohmann::json({"nearest", "oracle"}));
  EXPECT_EQ(c["n"], 2);
  for (const char* key : {"steps", "time"}) {
    const std::string lo = std::string("ci_") + key + "_lo", hi = std::string("ci_") + key + "_hi";
    const double mean =
        c[std::string(key) == "steps" ? "mean_diff_steps" : "mean_diff_time_s"].get<double>();
    EXPECT_LE(c[lo].get<double>(), mean) << key;
    EXPECT_GE(c[hi].get<double>(), mean) << key;
  }
  // The time difference agrees with the two rows' means.
  EXPECT_NEAR(c["mean_diff_time_s"].get<double>(),
              rows[0]["time_s_mean"].get<double>() - rows[1]["time_s_mean"].get<double>(), 1e-9);

  const Output table = RunVorex(args);
  ASSERT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("time/oracle"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("paired differences"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("nearest - oracle"), std::string::npos) << table.out;

  for (const char* bad :
       {"eval --worlds office --strategies nearest --seeds 1 --compare nearest,cost",
        "eval --worlds office --strategies nearest,cost --seeds 1 --compare nearest"}) {
    EXPECT_EQ(RunVorex(bad).exit_code, 2) << bad;
  }
}

TEST(CliTest, SimJsonPrintsOneObjectPerEpisodeWithTheDocumentedFields) {
  const Output o = RunVorex("sim --world office --strategy nearest --seed 7 --episodes 2 --json");
  ASSERT_EQ(o.exit_code, 0);
  std::istringstream lines(o.out);
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::json::parse(line);
    for (const char* key : {"world", "strategy", "robots", "seed", "steps", "time_s", "coverage",
                            "overlap", "path_m", "success", "wall_s"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
    EXPECT_EQ(j["world"], "office");
    EXPECT_EQ(j["strategy"], "nearest");
    EXPECT_EQ(j["seed"], 7 + count);
    ++count;
  }
  EXPECT_EQ(count, 2);
}

TEST(CliTest, SameSeedGivesTheSameJsonButWallTime) {
  auto run = [] {
    auto j =
        nlohmann::json::parse(RunVorex("sim --world office --strategy cost --seed 3 --json").out);
    j.erase("wall_s");
    return j;
  };
  EXPECT_EQ(run(), run());
}

TEST(CliTest, SimRecordsItsRunAndRunsShowsIt) {
  const std::string db =
      std::string(::testing::TempDir()) + "vorex_cli_test_" + std::to_string(getpid()) + ".db";
  std::remove(db.c_str());
  ASSERT_EQ(RunVorex("sim --world office --strategy nearest --seed 3 --episodes 2 --max-steps 4 "
                     "--json --db " +
                     db)
                .exit_code,
            0);
  const Output list = RunVorex("runs list --json --db " + db);
  ASSERT_EQ(list.exit_code, 0);
  const auto run = nlohmann::json::parse(list.out);
  EXPECT_EQ(run["strategy"], "nearest");
  EXPECT_EQ(run["world"], "office");
  EXPECT_EQ(run["status"], "finished");
  EXPECT_EQ(run["episodes"], 2);

  const Output show =
      RunVorex("runs show " + std::to_string(run["id"].get<int>()) + " --json --db " + db);
  ASSERT_EQ(show.exit_code, 0);
  const auto details = nlohmann::json::parse(show.out);
  ASSERT_EQ(details["episodes"].size(), 2u);
  for (const auto& e : details["episodes"]) {
    EXPECT_EQ(e["status"], "step_cap");
    EXPECT_EQ(e["steps"], 4);
    EXPECT_EQ(e["decisions"]["robot0"]["goals"], 4);
    EXPECT_EQ(e["decisions"]["robot1"]["goals"], 4);
  }
  EXPECT_EQ(RunVorex("runs show 999 --db " + db).exit_code, 2);
  EXPECT_EQ(RunVorex("runs list --db " + db + ".missing").exit_code, 2);
  std::remove(db.c_str());
}

TEST(CliTest, FleetNamesTheServersRunAndEpisodeWithoutClaimingTheyAreStored) {
  // The server stores an episode's end when it handles the fleet's last Bye, which nothing
  // answers: `vorex fleet` cannot know that it has happened when it prints.
  vorex::testing::TempDir dir("cli-fleet");
  vorex::testing::Daemon daemon(dir.path(), {"--strategy", "nearest"});
  const Output o =
      RunVorex("fleet --server " + daemon.url() + " --world office --seed 3 --max-steps 3");
  ASSERT_EQ(o.exit_code, 0) << o.out;
  EXPECT_EQ(o.out.find("stored as"), std::string::npos) << o.out;
  const size_t at = o.out.find("server: run ");
  ASSERT_NE(at, std::string::npos) << o.out;
  int run = 0, episode = 0;
  ASSERT_EQ(std::sscanf(o.out.c_str() + at, "server: run %d episode %d", &run, &episode), 2)
      << o.out;
  EXPECT_NE(o.out.find("once it has handled the robots' Bye"), std::string::npos) << o.out;
  EXPECT_EQ(daemon.Stop(), 0);
  // Once the server has stopped, the run it named holds the episode it named.
  const Output show =
      RunVorex("runs show " + std::to_string(run) + " --json --db " + daemon.db().string());
  ASSERT_EQ(show.exit_code, 0) << show.out;
  bool found = false;
  const nlohmann::json stored = nlohmann::json::parse(show.out);
  for (const nlohmann::json& e : stored["episodes"]) {
    if (e["id"].get<int>() != episode) continue;
    found = true;
    EXPECT_NE(e["status"].get<std::string>(), "running") << show.out;
  }
  EXPECT_TRUE(found) << "episode " << episode << " in " << show.out;
}

}  // namespace
