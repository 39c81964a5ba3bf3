#include "storage/observation_recorder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace vorex {
namespace {

namespace fs = std::filesystem;

LaserScan ScanOf(float range) {
  LaserScan scan;
  scan.angle_min = -1.0;
  scan.angle_increment = 0.5;
  scan.range_min = 0.1;
  scan.range_max = 5.0;
  scan.ranges = {range, range, range, range, range};
  return scan;
}

TEST(ObservationRecorderTest, KeepsOneObservationPerIntervalAndRobot) {
  ObservationRecorder recorder({.pose_interval_s = 0.2});
  // Stamps as a 0.1 s tick makes them: 0.1 * k, not exact multiples of 0.2.
  for (int k = 0; k <= 10; ++k) {
    recorder.Observe(0, 0.1 * k, {0.1 * k, 0, 0}, ScanOf(1.0f));
    if (k % 5 == 0) recorder.Observe(1, 0.1 * k, {0, 0.1 * k, 0}, ScanOf(2.0f));
  }
  // Robot 0 at 0, 0.2, ..., 1.0; robot 1 at 0, 0.5, 1.0.
  ASSERT_EQ(recorder.poses().size(), 9u);
  int robot0 = 0;
  for (const NewPose& p : recorder.poses()) robot0 += p.robot_index == 0 ? 1 : 0;
  EXPECT_EQ(robot0, 6);
  EXPECT_TRUE(recorder.scans().empty()) << "scans are off by default";
  EXPECT_FALSE(recorder.Observe(0, 0.5, {}, ScanOf(1.0f))) << "earlier than the last recorded";
}

TEST(ObservationRecorderTest, IntervalZeroKeepsEveryObservationAndItsScan) {
  ObservationRecorder recorder({.pose_interval_s = 0.0, .scans = true});
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(recorder.Observe(2, 0.01 * k, {}, ScanOf(k)));
  EXPECT_EQ(recorder.poses().size(), 4u);
  ASSERT_EQ(recorder.scans().size(), 4u);
  EXPECT_EQ(recorder.scans()[3].scan.ranges[0], 3.0f);
  EXPECT_EQ(recorder.scans()[3].robot_index, 2);
}

TEST(ObservationRecorderTest, FlushWritesTheBufferAndEmptiesIt) {
  std::string pattern = (fs::temp_directory_path() / "vorex_recorder_XXXXXX").string();
  ASSERT_NE(mkdtemp(pattern.data()), nullptr);
  const fs::path dir = pattern;
  {
    RunStore store(dir / "r.db");
    const RunId run = store.CreateRun({.strategy = "cost", .world = "hall"});
    const EpisodeId episode = store.BeginEpisode(run, 0, 1);
    store.AddRobot(episode, 0, "robot0", RobotSpec{});
    ObservationRecorder recorder({.pose_interval_s = 0.0, .scans = true});
    recorder.Observe(0, 1.0, {1, 2, 0.5}, ScanOf(1.5f));
    recorder.Flush(store, episode);
    EXPECT_TRUE(recorder.poses().empty());
    EXPECT_TRUE(recorder.scans().empty());
    recorder.Observe(3, 2.0, {}, ScanOf(1.5f));  // robot 3 is not registered
    EXPECT_THROW(recorder.Flush(store, episode), StorageError);
    EXPECT_TRUE(recorder.poses().empty()) << "a failed flush does not keep the buffer";
    ASSERT_EQ(store.ListPoses(episode).size(), 1u);
    EXPECT_EQ(store.ListPoses(episode)[0].pose, (Pose2{1, 2, 0.5}));
    ASSERT_EQ(store.ListScans(episode).size(), 1u);
    EXPECT_FLOAT_EQ(store.ListScans(episode)[0].scan.ranges[4], 1.5f);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vorex
