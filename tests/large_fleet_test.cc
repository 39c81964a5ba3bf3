// A 32-robot simulated fleet over TCP, and one over DDS, on the real warehouse map
// (../shared/maps/nav2, 30 m x 50 m at 0.03 m/cell) against a real vorexd (issue 12, "Large
// fleets"). To stay within CI's budget on two cores the fleet explores to a reduced target coverage
// (kTarget, of the map's explorable free area) instead of the paper's 90 %; README, "Operating a
// running fleet", has the figures.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "storage/run_store.h"
#include "tests/daemon_process.h"
#include "tests/dds_domain.h"

namespace vorex {
namespace {

using testing::Daemon;
using testing::RunCommand;
using testing::TempDir;

constexpr int kRobots = 32;
constexpr const char* kTarget = "0.5";

std::filesystem::path Warehouse() {
  const char* source = std::getenv("VOREX_SOURCE_DIR");
  return std::filesystem::path(source != nullptr ? source : ".") / ".." / "shared" / "maps" /
         "nav2" / "warehouse.yaml";
}

TEST(LargeFleetTest, ThirtyTwoRobotsOverTcpExploreTheWarehouse) {
  ASSERT_TRUE(std::filesystem::exists(Warehouse())) << Warehouse();
  TempDir dir("large-fleet");
  std::string out;
  int code = -1;
  {
    Daemon d(dir.path(), {"--strategy", "nearest"});
    std::tie(out, code) =
        RunCommand(std::string(VOREX_CLI) + " fleet --server " + d.url() + " --world " +
                   Warehouse().string() + " --robots " + std::to_string(kRobots) +
                   " --seed 11 --target-coverage " + kTarget + " --timeout 600 --json 2>/dev/null");
    EXPECT_EQ(d.Stop(), 0);
  }
  ASSERT_EQ(code, 0) << out;
  const nlohmann::json result = nlohmann::json::parse(out.substr(0, out.find('\n')));
  EXPECT_TRUE(result["success"].get<bool>()) << out;
  EXPECT_EQ(result["robots"], kRobots);
  EXPECT_GE(result["coverage"].get<double>(), std::stod(kTarget));
  // Every robot registered and was decided for; the episode is stored as reached.
  RunStore store(dir.path() / "vorex.db", RunStoreOptions{.read_only = true});
  const EpisodeId episode{static_cast<int64_t>(result["server"]["episode"].get<uint64_t>())};
  EXPECT_EQ(store.GetEpisode(episode)->status, EpisodeStatus::kSuccess);
  std::set<int> decided;
  for (const StoredDecision& d : store.ListDecisions(episode)) decided.insert(d.robot_index);
  EXPECT_EQ(decided.size(), static_cast<size_t>(kRobots));
}

// The same warehouse over DDS (each robot its own participant, on the loopback
// configuration): 32 robots to the same reduced target.
TEST(LargeFleetTest, ThirtyTwoRobotsOverDdsExploreTheWarehouse) {
  ASSERT_TRUE(std::filesystem::exists(Warehouse())) << Warehouse();
  const char* source = std::getenv("VOREX_SOURCE_DIR");
  const std::string config =
      std::string(source != nullptr ? source : ".") + "/deploy/cyclonedds-loopback.xml";
  const std::string domain = std::to_string(testing::LeaseDdsDomain());
  TempDir dir("large-fleet-dds");
  std::string out;
  int code = -1;
  {
    Daemon d(dir.path(), {"--strategy", "nearest", "--dds-domain", domain, "--dds-config", config,
                          "--dds-loopback"});
    std::tie(out, code) = RunCommand(
        std::string(VOREX_CLI) + " fleet --server dds://" + domain + " --dds-config " + config +
        " --world " + Warehouse().string() + " --robots " + std::to_string(kRobots) +
        " --seed 11 " + "--target-coverage " + kTarget + " --timeout 600 --json " + "2>/dev/null");
    EXPECT_EQ(d.Stop(), 0);
  }
  ASSERT_EQ(code, 0) << out;
  const nlohmann::json result = nlohmann::json::parse(out.substr(0, out.find('\n')));
  EXPECT_TRUE(result["success"].get<bool>()) << out;
  EXPECT_EQ(result["robots"], kRobots);
  RunStore store(dir.path() / "vorex.db", RunStoreOptions{.read_only = true});
  const EpisodeId episode{static_cast<int64_t>(result["server"]["episode"].get<uint64_t>())};
  EXPECT_EQ(store.GetEpisode(episode)->status, EpisodeStatus::kSuccess);
  std::set<int> decided;
  for (const StoredDecision& d : store.ListDecisions(episode)) decided.insert(d.robot_index);
  EXPECT_EQ(decided.size(), static_cast<size_t>(kRobots));
}

}  // namespace
}  // namespace vorex
