#include "web_export/mcap_export.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace vorex {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class McapExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "vorex_mcap_export_XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// An ended episode of two robots: poses every 0.25 s for 2 s, a scan of robot1 at 0.5 s, two
// decisions (one without a target), metrics of steps 1 and 2, snapshots at steps 1 and 2.
EpisodeId StoreEpisode(RunStore& store) {
  const RunId run = store.CreateRun({.strategy = "cost", .world = "hall"});
  const EpisodeId episode = store.BeginEpisode(run, 0, 3);
  store.AddRobot(episode, 0, "robot0", RobotSpec{});
  store.AddRobot(episode, 1, "robot1", RobotSpec{});
  std::vector<NewPose> poses;
  for (int k = 0; k <= 8; ++k) {
    for (int r = 0; r < 2; ++r) poses.push_back({r, 0.25 * k, {0.1 * k, 1.0 * r, 0.0}});
  }
  store.RecordPoses(episode, poses);
  NewScan scan{.robot_index = 1, .stamp_s = 0.5, .pose = {0.2, 1.0, 0.0}};
  scan.scan = {-1.0, 0.5, 0.1, 5.0, {1.0f, 2.0f, 3.0f, 4.0f, 5.0f}};
  store.RecordScan(episode, scan);
  store.RecordDecision({episode, 0, 1, 0.0, {0, 0, 0}, Point2{1, 1}, {{0, 0}, {2, 0}, {2, 2}}});
  store.RecordDecision({episode, 1, 1, 0.0, {0, 1, 0}, std::nullopt, {}});
  store.RecordStepMetrics(episode, {1, 0.0, 0.1, 1.0, std::nullopt});
  store.RecordStepMetrics(episode, {2, 1.0, 0.5, 5.0, std::nullopt});
  const GridGeometry geometry(0.5, {-1, -1}, {4, 4});
  store.SaveMapSnapshot(episode, 1, OccupancyGrid(geometry));
  store.SaveMapSnapshot(episode, 2, OccupancyGrid(geometry, 0));
  store.EndEpisode(episode, {.status = EpisodeStatus::kSuccess,
                             .steps = 2,
                             .time_s = 3.0,
                             .coverage = 0.5,
                             .overlap = 0.25});
  return episode;
}

TEST_F(McapExportTest, WritesEveryTopicOfTheStoredEpisode) {
  RunStore store(dir_ / "r.db");
  const EpisodeId episode = StoreEpisode(store);
  const McapExportSummary summary =
      ExportEpisodeMcap(store, episode, dir_ / "e.mcap", {.path_period_s = 1.0});
  const std::map<std::string, int64_t> want = {
      {"/map", 3},            // steps 1 and 2, and the newest again at the end (3 s)
      {"/vorex/metrics", 3},  // steps 1 and 2, and the totals
      {"/tf", 1},             // with the one scan
      {"/robot0/pose", 9},    // every stored pose
      {"/robot1/pose", 9},
      {"/robot0/path", 3},  // at 0, 1 and 2 s (its last pose)
      {"/robot1/path", 3},
      {"/robot0/goal_pose", 1},  // robot1's decision has no target
      {"/robot0/cell", 1},       // and no cell
      {"/robot1/scan", 1},
  };
  EXPECT_EQ(summary.messages_by_topic, want);
  EXPECT_EQ(summary.messages, 34);
  EXPECT_EQ(summary.end_s, 3.0);
  EXPECT_EQ(summary.file_bytes, fs::file_size(dir_ / "e.mcap"));
  std::ifstream in(dir_ / "e.mcap", std::ios::binary);
  const std::string bytes(std::istreambuf_iterator<char>(in), {});
  EXPECT_EQ(bytes.substr(0, 8), "\x89MCAP0\r\n");
  EXPECT_EQ(bytes.substr(bytes.size() - 8), "\x89MCAP0\r\n");
}

TEST_F(McapExportTest, AnEpisodeWithoutScansHasNoScanOrTfTopic) {
  RunStore store(dir_ / "r.db");
  const RunId run = store.CreateRun({.strategy = "cost", .world = "hall"});
  const EpisodeId episode = store.BeginEpisode(run, 0, 3);
  store.AddRobot(episode, 0, "robot0", RobotSpec{});
  const NewPose pose{0, 0.5, {1, 2, 0}};
  store.RecordPoses(episode, std::span(&pose, 1));
  const McapExportSummary summary = ExportEpisodeMcap(store, episode, dir_ / "e.mcap");
  EXPECT_EQ(summary.messages_by_topic,
            (std::map<std::string, int64_t>{{"/robot0/pose", 1}, {"/robot0/path", 1}}));
}

TEST_F(McapExportTest, AGeodesicCellIsAnOccupancyGridOnTheCellGridTopic) {
  RunStore store(dir_ / "r.db");
  const RunId run = store.CreateRun({.strategy = "voronoi", .world = "hall"});
  const EpisodeId episode = store.BeginEpisode(run, 0, 3);
  store.AddRobot(episode, 0, "robot0", RobotSpec{});
  const GridGeometry geometry(0.5, {-1, -1}, {4, 4});
  NewDecision first{episode, 0, 1, 0.5, {0, 0, 0}, Point2{1, 1}};
  first.cell_kind = CellKind::kGeodesic;
  first.cell_runs = {{1, 0, 2}, {3, 2, 3}};
  first.cell_geometry = geometry;
  store.RecordDecision(first);
  // A geodesic cell of no map cell (the robot owned no candidate) draws nothing.
  NewDecision second{episode, 0, 2, 1.0, {0, 0, 0}, Point2{1, 0}};
  second.cell_kind = CellKind::kGeodesic;
  second.cell_geometry = geometry;
  store.RecordDecision(second);
  const McapExportSummary summary = ExportEpisodeMcap(store, episode, dir_ / "e.mcap");
  EXPECT_EQ(summary.messages_by_topic,
            (std::map<std::string, int64_t>{{"/robot0/goal_pose", 2}, {"/robot0/cell_grid", 1}}));
  std::ifstream in(dir_ / "e.mcap", std::ios::binary);
  const std::string bytes(std::istreambuf_iterator<char>(in), {});
  EXPECT_THAT(bytes, HasSubstr("/robot0/cell_grid"));
  EXPECT_THAT(bytes, HasSubstr("nav_msgs/msg/OccupancyGrid"));
}

// An odom robot (issue 14): its poses, path and scan transform are in its own "<robot>/odom"
// frame, and each estimate the server made of that frame is a map -> <robot>/odom transform on
// /tf at its stamp; an estimate withdrawn (aligned false) is not.
TEST_F(McapExportTest, AnOdomRobotsPosesAreInItsOdomFrameAndItsAlignmentsOnTf) {
  RunStore store(dir_ / "r.db");
  const RunId run = store.CreateRun({.strategy = "cost", .world = "hall"});
  const EpisodeId episode = store.BeginEpisode(run, 0, 3);
  store.AddRobot(episode, 0, "robot0", RobotSpec{});
  store.AddRobot(episode, 1, "robot1", RobotSpec{}, GoalFrame::kOdom);
  const std::vector<NewPose> poses = {{0, 0.5, {1, 2, 0}}, {1, 0.5, {0, 0, 0}}};
  store.RecordPoses(episode, poses);
  NewScan scan{.robot_index = 1, .stamp_s = 0.5, .pose = {0.0, 0.0, 0.0}};
  scan.scan = {-1.0, 0.5, 0.1, 5.0, {1.0f, 2.0f, 3.0f, 4.0f, 5.0f}};
  store.RecordScan(episode, scan);
  store.RecordAlignment(episode, {1, {true, {3.0, -1.0, 0.5}, 0.7, 0.98, 1, 1.0}});
  store.RecordAlignment(episode, {1, {false, {}, 0.0, 0.0, 2, 2.0}});
  ASSERT_EQ(store.ListAlignments(episode).size(), 2u);
  ASSERT_EQ(store.ListRobots(episode)[1].frame, GoalFrame::kOdom);
  McapExportOptions options;
  options.writer.compression = mcap::Compression::kNone;
  const McapExportSummary summary = ExportEpisodeMcap(store, episode, dir_ / "e.mcap", options);
  EXPECT_EQ(summary.messages_by_topic.at("/tf"), 2);  // the scan's and the one estimate
  std::ifstream in(dir_ / "e.mcap", std::ios::binary);
  const std::string bytes(std::istreambuf_iterator<char>(in), {});
  EXPECT_THAT(bytes, HasSubstr("robot1/odom"));
  EXPECT_THAT(bytes, ::testing::Not(HasSubstr("robot0/odom")));
}

TEST_F(McapExportTest, AnUnknownEpisodeOrAnUnwritableFileIsAnErrorNamingIt) {
  RunStore store(dir_ / "r.db");
  const EpisodeId episode = StoreEpisode(store);
  try {
    ExportEpisodeMcap(store, EpisodeId{episode.value + 7}, dir_ / "e.mcap");
    FAIL() << "exported an unknown episode";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no episode " + std::to_string(episode.value + 7)));
  }
  EXPECT_FALSE(fs::exists(dir_ / "e.mcap"));
  const fs::path unwritable = dir_ / "missing-dir" / "e.mcap";
  try {
    ExportEpisodeMcap(store, episode, unwritable);
    FAIL() << "wrote into a missing directory";
  } catch (const mcap::McapError& e) {
    EXPECT_THAT(e.what(), HasSubstr(unwritable.string()));
  }
}

}  // namespace
}  // namespace vorex
