#include "sim/lidar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <iostream>
#include <numbers>
#include <random>
#include <vector>

#include "core/raycast.h"

namespace vorex {
namespace {

constexpr double kPi = std::numbers::pi;

// A 10 m x 10 m room at 0.1 m with walls 0.2 m thick, and a wall [6.0, 6.2] x [0, 10].
World RoomWithWall() {
  OccupancyGrid map(GridGeometry(0.1, {0.0, 0.0}, {100, 100}), kFree);
  for (int y = 0; y < 100; ++y) {
    for (int x = 0; x < 100; ++x) {
      if (x < 2 || y < 2 || x >= 98 || y >= 98 || x == 60 || x == 61) map.Set({x, y}, kOccupied);
    }
  }
  return World("room", map);
}

// An obstacle-free 20 m x 20 m grid (only its edge is opaque).
World OpenField() {
  return World("field", OccupancyGrid(GridGeometry(0.1, {-10.0, -10.0}, {200, 200}), kFree));
}

// The beam of a 720-beam scan (angle_min -pi) that points along "angle" in the sensor frame.
size_t BeamAt(double angle) {
  return static_cast<size_t>(std::lround((angle + kPi) / (kPi / 360)));
}

TEST(LidarTest, ScanHasTheSpecsGeometry) {
  const World w = OpenField();
  std::mt19937_64 rng(1);
  const LidarSpec spec;
  const LaserScan scan = SimulateScan(w, {0.0, 0.0, 0.3}, spec, {}, rng);
  ASSERT_EQ(scan.ranges.size(), 720u);
  EXPECT_EQ(scan.angle_min, -kPi);
  EXPECT_DOUBLE_EQ(scan.angle_increment, 2 * kPi / 720);
  EXPECT_EQ(scan.range_min, spec.range_min);
  EXPECT_EQ(scan.range_max, 5.0);
}

TEST(LidarTest, BeamsThatHitNothingReadExactlyRangeMax) {
  const World w = OpenField();
  std::mt19937_64 rng(1);
  const LaserScan scan = SimulateScan(w, {0.05, 0.05, 1.0}, LidarSpec{}, {}, rng);
  for (size_t i = 0; i < scan.ranges.size(); ++i) {
    EXPECT_EQ(scan.ranges[i], 5.0f) << i;
    EXPECT_TRUE(scan.IsMaxRange(i));
  }
}

TEST(LidarTest, ScanOfAKnownWallGivesTheExactDistance) {
  const World w = RoomWithWall();
  std::mt19937_64 rng(1);
  const LaserScan scan = SimulateScan(w, {3.05, 5.05, 0.0}, LidarSpec{}, {}, rng);
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(0.0)], 2.95f);
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(kPi / 4)], static_cast<float>(2.95 * std::numbers::sqrt2));
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(-kPi / 4)], static_cast<float>(2.95 * std::numbers::sqrt2));
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(-kPi)], 2.85f);     // west outer wall at x = 0.2
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(kPi / 2)], 4.75f);  // north outer wall at y = 9.8
  EXPECT_FALSE(scan.IsMaxRange(BeamAt(0.0)));
}

TEST(LidarTest, BeamsTurnWithTheSensor) {
  const World w = RoomWithWall();
  std::mt19937_64 rng(1);
  const LaserScan scan = SimulateScan(w, {3.05, 5.05, kPi / 2}, LidarSpec{}, {}, rng);
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(-kPi / 2)], 2.95f);  // the wall to the east
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(0.0)], 4.75f);       // straight ahead: north
}

TEST(LidarTest, TheGridEdgeIsOpaque) {
  const World w = OpenField();
  std::mt19937_64 rng(1);
  const LaserScan scan = SimulateScan(w, {8.0, 0.05, 0.0}, LidarSpec{}, {}, rng);
  EXPECT_NEAR(scan.ranges[BeamAt(0.0)], 2.0f, 1e-5);
}

TEST(LidarTest, OtherRobotsAreSeenAndHideWhatIsBehindThem) {
  const World w = RoomWithWall();
  std::mt19937_64 rng(1);
  const std::vector<Disc> others = {{{4.05, 5.05}, 0.105}, {{3.05, 6.05}, 0.2}};
  const LaserScan scan = SimulateScan(w, {3.05, 5.05, 0.0}, LidarSpec{}, others, rng);
  EXPECT_NEAR(scan.ranges[BeamAt(0.0)], 0.895f, 1e-6);
  EXPECT_NEAR(scan.ranges[BeamAt(kPi / 2)], 0.8f, 1e-6);
  // A beam that grazes past the first disc still reaches the wall.
  EXPECT_FLOAT_EQ(scan.ranges[BeamAt(-kPi / 4)], static_cast<float>(2.95 * std::numbers::sqrt2));
}

TEST(LidarTest, ADiscContainingTheSensorIsIgnored) {
  const World w = OpenField();
  std::mt19937_64 rng(1);
  const std::vector<Disc> fleet = {{{0.05, 0.05}, 0.105}};
  const LaserScan scan = SimulateScan(w, {0.05, 0.05, 0.0}, LidarSpec{}, fleet, rng);
  for (size_t i = 0; i < scan.ranges.size(); ++i) EXPECT_TRUE(scan.IsMaxRange(i));
}

TEST(LidarTest, NoiselessBeamsMatchCoreCastRay) {
  const ScanSimulator lidar{LidarSpec{}};
  std::mt19937_64 rng(9);
  for (const char* spec : {"office", "hall", "corridor", "random:3"}) {
    const World w = MakeWorld(spec);
    for (uint64_t seed = 0; seed < 3; ++seed) {
      for (const Pose2& pose : w.SampleStarts(4, 0.105, seed)) {
        const LaserScan scan = lidar.Simulate(w, pose, {}, rng);
        for (size_t i = 0; i < scan.ranges.size(); ++i) {
          const double expected = CastRay(w.geometry(), pose.position(), pose.yaw + scan.AngleOf(i),
                                          5.0, [&](Cell c) { return w.IsObstacle(c); });
          ASSERT_NEAR(scan.ranges[i], expected, 1e-5) << spec << " beam " << i;
        }
      }
    }
  }
}

TEST(LidarTest, NoiseIsSeededGaussianAndKeepsMaxRange) {
  const World w = RoomWithWall();
  LidarSpec spec;
  spec.range_noise_stddev = 0.02;
  spec.range_max = 3.5;
  const Pose2 pose{3.05, 5.05, 0.2};
  std::mt19937_64 clean_rng(1);
  const LaserScan clean = SimulateScan(
      w, pose, LidarSpec{spec.beams, spec.angle_min, spec.range_min, spec.range_max, 0.0}, {},
      clean_rng);
  std::mt19937_64 a(77), b(77), c(78);
  const LaserScan first = SimulateScan(w, pose, spec, {}, a);
  const LaserScan again = SimulateScan(w, pose, spec, {}, b);
  const LaserScan other = SimulateScan(w, pose, spec, {}, c);
  EXPECT_EQ(first.ranges, again.ranges);
  EXPECT_NE(first.ranges, other.ranges);
  double sum = 0.0, sum_sq = 0.0;
  int hits = 0, max_range = 0;
  for (size_t i = 0; i < clean.ranges.size(); ++i) {
    if (clean.IsMaxRange(i)) {
      EXPECT_EQ(first.ranges[i], 3.5f);
      ++max_range;
      continue;
    }
    EXPECT_GE(first.ranges[i], spec.range_min);
    EXPECT_LT(first.ranges[i], spec.range_max);
    if (clean.ranges[i] < 3.3f) {
      const double e = first.ranges[i] - clean.ranges[i];
      sum += e;
      sum_sq += e * e;
      ++hits;
    }
  }
  ASSERT_GT(hits, 200);
  EXPECT_GT(max_range, 50);
  EXPECT_NEAR(sum / hits, 0.0, 0.005);
  EXPECT_NEAR(std::sqrt(sum_sq / hits), 0.02, 0.004);
}

TEST(LidarTest, ARangeMaxThatIsNotAFloatStillReadsAsMaxRange) {
  const World w = OpenField();
  LidarSpec spec;
  spec.range_max = 3.3;  // not representable as a float
  std::mt19937_64 rng(1);
  const LaserScan scan = SimulateScan(w, {0.0, 0.0, 0.0}, spec, {}, rng);
  for (size_t i = 0; i < scan.ranges.size(); ++i) EXPECT_TRUE(scan.IsMaxRange(i));
}

TEST(LidarTest, SimulateScanFollowsSpecChanges) {
  const World w = OpenField();
  std::mt19937_64 rng(1);
  LidarSpec coarse;
  coarse.beams = 90;
  EXPECT_EQ(SimulateScan(w, {}, LidarSpec{}, {}, rng).ranges.size(), 720u);
  EXPECT_EQ(SimulateScan(w, {}, coarse, {}, rng).ranges.size(), 90u);
  EXPECT_EQ(SimulateScan(w, {}, LidarSpec{}, {}, rng).ranges.size(), 720u);
}

TEST(LidarTest, ReportsTheTimeOfOneScan) {
  const World w = MakeWorld("hall");
  const std::vector<Pose2> poses = w.SampleStarts(3, 0.105, 1);
  const std::vector<Disc> others = {{poses[1].position(), 0.105}, {poses[2].position(), 0.105}};
  LidarSpec spec;
  spec.range_noise_stddev = 0.01;
  std::mt19937_64 rng(2);
  constexpr int kScans = 200;
  float checksum = 0.0f;
  // Thread CPU time: the build machine is shared, wall time says little.
  const auto cpu_us = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
  };
  const double start = cpu_us();
  for (int i = 0; i < kScans; ++i) {
    checksum += SimulateScan(w, poses[i % 3], spec, others, rng).ranges[i % 720];
  }
  const double us = (cpu_us() - start) / kScans;
  std::cout << "SimulateScan (720 beams, 5 m, hall, 2 other robots, noise): " << us
            << " us CPU per scan\n";
  RecordProperty("scan_us", std::to_string(us));
  EXPECT_GT(checksum, 0.0f);
}

}  // namespace
}  // namespace vorex
