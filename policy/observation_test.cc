#include "policy/observation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace vorex {
namespace {

constexpr double kPi = std::numbers::pi;

RobotView At(int id, double x, double y, double yaw = 0.0) {
  RobotView view;
  view.id = RobotId(id);
  view.pose = {x, y, yaw};
  return view;
}

// A 720-beam scan over [-pi, pi) whose beam i reads "range(i)".
template <typename Range>
LaserScan Scan720(Range range) {
  LaserScan scan;
  scan.angle_min = -kPi;
  scan.angle_increment = 2.0 * kPi / 720.0;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  for (int i = 0; i < 720; ++i) scan.ranges.push_back(static_cast<float>(range(i)));
  return scan;
}

TEST(ObservationTest, HasTheConfiguredFixedLength) {
  const ObservationConfig config;
  EXPECT_EQ(ObservationSize(config), 120 + 3 * 3 + 2);
  const RobotView self = At(0, 1.0, 1.0);
  EXPECT_EQ(MakeObservation(self, {}, config).size(), 131u);
  const std::vector<RobotView> many = {At(1, 2, 2), At(2, 3, 3), At(3, 4, 4), At(4, 5, 5),
                                       At(5, 6, 6)};
  EXPECT_EQ(MakeObservation(self, many, config).size(), 131u);
}

TEST(ObservationTest, SubsamplesEverySixthBeamOfTheSimulatorsScanFromBeamZero) {
  // Beam i reads i / 1000 m, so each kept value identifies its beam.
  const LaserScan scan = Scan720([](int i) { return i / 1000.0; });
  RobotView self = At(0, 0, 0);
  self.scan = &scan;
  ObservationConfig config;
  config.range_max = 1.0;
  const auto obs = MakeObservation(self, {}, config);
  for (int i = 0; i < 120; ++i) {
    EXPECT_NEAR(obs[i], 6 * i / 1000.0, 1e-6) << "sample " << i;
  }
}

// The range [m] a made-up room shows in direction "angle" [rad, sensor frame]: smooth, with
// no symmetry, so a sample read in the wrong direction shows.
double RoomRange(double angle) {
  return 2.5 + 1.2 * std::sin(angle) + 0.7 * std::cos(2.0 * angle + 0.4);
}

// "beams" beams from "angle_min" [rad] with increment "increment" [rad], beam i reading
// RoomRange of its direction.
LaserScan RoomScan(int beams, double angle_min, double increment) {
  LaserScan scan;
  scan.angle_min = angle_min;
  scan.angle_increment = increment;
  scan.range_min = 0.12;
  scan.range_max = 5.0;
  for (int i = 0; i < beams; ++i) {
    scan.ranges.push_back(static_cast<float>(RoomRange(angle_min + i * increment)));
  }
  return scan;
}

std::vector<float> ObserveScan(const LaserScan& scan) {
  RobotView self = At(0, 1.0, 2.0, 0.4);
  self.scan = &scan;
  return MakeObservation(self, {}, ObservationConfig{});
}

TEST(ObservationTest, SameScanNumberedFromAngleMinZeroGivesTheSameObservation) {
  // One physical scan, reported as the simulator does (angle_min -pi) and as a TurtleBot3's
  // LDS-01 does (angle_min 0): beam i of the second is beam i + 360 of the first.
  const LaserScan from_minus_pi = Scan720([](int i) { return 0.5 + (i * 37 % 101) / 25.0; });
  LaserScan from_zero = from_minus_pi;
  from_zero.angle_min = 0.0;
  for (int i = 0; i < 720; ++i) from_zero.ranges[i] = from_minus_pi.ranges[(i + 360) % 720];
  const std::vector<float> a = ObserveScan(from_minus_pi);
  EXPECT_EQ(a, ObserveScan(from_zero));
  // And any other numbering, clockwise included: beam i at pi/3 - i * increment.
  LaserScan clockwise = from_minus_pi;
  clockwise.angle_min = kPi / 3.0;
  clockwise.angle_increment = -from_minus_pi.angle_increment;
  for (int i = 0; i < 720; ++i) {
    // pi/3 - i * inc is -pi + (480 - i) * inc, beam (480 - i) mod 720 of the first scan.
    clockwise.ranges[i] = from_minus_pi.ranges[((480 - i) % 720 + 720) % 720];
  }
  EXPECT_EQ(a, ObserveScan(clockwise));
}

TEST(ObservationTest, ReadsScansOfOtherBeamCountsByDirection) {
  const double step = 2.0 * kPi / 120.0;  // [rad] between samples
  const std::vector<float> reference = ObserveScan(RoomScan(720, -kPi, 2.0 * kPi / 720.0));
  for (int j = 0; j < 120; ++j) {
    EXPECT_NEAR(reference[j], RoomRange(-kPi + j * step) / 5.0, 1e-6) << "sample " << j;
  }
  // 1440 beams from 0: every sample direction is a beam, so the same values.
  const std::vector<float> dense = ObserveScan(RoomScan(1440, 0.0, 2.0 * kPi / 1440.0));
  for (int j = 0; j < 120; ++j) EXPECT_NEAR(dense[j], reference[j], 1e-6) << "sample " << j;
  // 360 beams, the first a third of a beam past 0.1 rad: each sample reads the beam nearest its
  // direction, at most half a beam (0.5 degrees) away, where the room's range differs by at
  // most 0.5 deg * max |RoomRange'| (< 2.6 m/rad) / 5 m.
  const double inc = 2.0 * kPi / 360.0;
  const std::vector<float> sparse = ObserveScan(RoomScan(360, 0.1 + inc / 3.0, inc));
  for (int j = 0; j < 120; ++j) {
    EXPECT_NEAR(sparse[j], reference[j], 0.5 * inc * 2.6 / 5.0) << "sample " << j;
  }
  // 80 beams, fewer than the samples: neighbouring samples share the nearest beam (no sample
  // lies halfway between two beams).
  const std::vector<float> coarse = ObserveScan(RoomScan(80, -kPi, 2.0 * kPi / 80.0));
  for (int j = 0; j < 120; ++j) {
    const int beam = static_cast<int>(std::lround(j * 80.0 / 120.0)) % 80;
    EXPECT_NEAR(coarse[j], RoomRange(-kPi + beam * 2.0 * kPi / 80.0) / 5.0, 1e-6) << j;
  }
}

TEST(ObservationTest, DirectionsOutsideAPartialFieldOfViewReadAsMaxRange) {
  // A 270-degree LiDAR from -3pi/4, 1 m everywhere it sees: the samples behind the robot
  // (|angle| > 3pi/4 plus half a beam) read max range, the others 1 m.
  LaserScan scan;
  scan.angle_min = -0.75 * kPi;
  scan.angle_increment = 1.5 * kPi / 539.0;
  scan.range_max = 5.0;
  scan.ranges.assign(540, 1.0f);
  const std::vector<float> obs = ObserveScan(scan);
  for (int j = 0; j < 120; ++j) {
    const double angle = ObservationSampleAngle(j, 120);
    const bool seen = std::abs(angle) <= 0.75 * kPi + scan.angle_increment / 2.0;
    EXPECT_FLOAT_EQ(obs[j], seen ? 0.2f : 1.0f) << "sample " << j << " at " << angle;
  }
}

TEST(ObservationTest, BeamTowardFindsTheNearestBeamModuloAFullTurn) {
  LaserScan scan;
  scan.angle_min = 0.0;
  scan.angle_increment = kPi / 2.0;
  scan.ranges.assign(4, 1.0f);  // beams at 0, pi/2, pi, 3pi/2
  EXPECT_EQ(BeamToward(scan, 0.1), 0u);
  EXPECT_EQ(BeamToward(scan, -0.1), 0u);  // just before angle_min: beam 0 again
  EXPECT_EQ(BeamToward(scan, -kPi / 2.0), 3u);
  EXPECT_EQ(BeamToward(scan, kPi / 4.0 - 0.01), 0u);
  EXPECT_EQ(BeamToward(scan, kPi / 4.0 + 0.01), 1u);
  EXPECT_EQ(BeamToward(scan, 7.0 * kPi / 4.0 + 0.01), 0u);
  scan.ranges.resize(2);  // beams at 0 and pi/2 only
  EXPECT_EQ(BeamToward(scan, kPi), std::nullopt);
  EXPECT_EQ(BeamToward(scan, kPi / 2.0 + kPi / 4.0), 1u);
  scan.angle_increment = 0.0;
  EXPECT_EQ(BeamToward(scan, 0.0), std::nullopt);
  EXPECT_EQ(BeamToward(LaserScan{}, 0.0), std::nullopt);
}

TEST(ObservationTest, NormalisesRangesToUnitIntervalByRangeMax) {
  const LaserScan scan = Scan720([](int i) {
    if (i == 0) return 2.5;
    if (i == 6) return 7.0;  // beyond range_max
    if (i == 12) return static_cast<double>(NAN);
    if (i == 18) return static_cast<double>(INFINITY);
    if (i == 24) return -1.0;
    if (i == 30) return static_cast<double>(-INFINITY);  // REP-117: too close to measure
    return 5.0;
  });
  RobotView self = At(0, 0, 0);
  self.scan = &scan;
  const auto obs = MakeObservation(self, {}, ObservationConfig{});
  EXPECT_FLOAT_EQ(obs[0], 0.5f);
  EXPECT_FLOAT_EQ(obs[1], 1.0f);
  EXPECT_FLOAT_EQ(obs[2], 1.0f);
  EXPECT_FLOAT_EQ(obs[3], 1.0f);
  EXPECT_FLOAT_EQ(obs[4], 0.0f);
  EXPECT_FLOAT_EQ(obs[5], 0.0f);
  for (float v : obs) {
    EXPECT_GE(v, -1.0f);
    EXPECT_LE(v, 1.0f);
  }
}

TEST(ObservationTest, MissingScanReadsAsMaxRange) {
  const auto obs = MakeObservation(At(0, 0, 0), {}, ObservationConfig{});
  for (int i = 0; i < 120; ++i) EXPECT_FLOAT_EQ(obs[i], 1.0f);
}

TEST(ObservationTest, KeepsTheNearestRobotsNearestFirstAndTiesByAscendingId) {
  ObservationConfig config;
  config.max_other_robots = 2;
  const RobotView self = At(0, 0, 0);
  // Robots 3 and 2 tie at 2 m; robot 1 at 3 m is dropped; robot 0 (self's id) is skipped.
  const std::vector<RobotView> others = {At(1, 3, 0), At(3, 0, 2), At(2, 0, -2), At(0, 0.1, 0)};
  const auto obs = MakeObservation(self, others, config);
  ASSERT_EQ(obs.size(), static_cast<size_t>(ObservationSize(config)));
  // Robot 2 (below: bearing -pi/2) first, then robot 3 (above: +pi/2).
  EXPECT_FLOAT_EQ(obs[120], 0.2f);
  EXPECT_NEAR(obs[121], -1.0, 1e-6);
  EXPECT_FLOAT_EQ(obs[123], 0.2f);
  EXPECT_NEAR(obs[124], 1.0, 1e-6);
}

TEST(ObservationTest, PadsAbsentRobotsWithFarAndNoDirection) {
  const auto obs =
      MakeObservation(At(0, 0, 0), std::vector<RobotView>{At(1, 1, 0)}, ObservationConfig{});
  EXPECT_FLOAT_EQ(obs[120], 0.1f);
  for (int j = 1; j < 3; ++j) {
    EXPECT_FLOAT_EQ(obs[120 + 3 * j], 1.0f);
    EXPECT_FLOAT_EQ(obs[121 + 3 * j], 0.0f);
    EXPECT_FLOAT_EQ(obs[122 + 3 * j], 0.0f);
  }
}

TEST(ObservationTest, ClampsRobotDistanceAtTheScale) {
  const auto obs =
      MakeObservation(At(0, 0, 0), std::vector<RobotView>{At(1, 50, 0)}, ObservationConfig{});
  EXPECT_FLOAT_EQ(obs[120], 1.0f);
  EXPECT_NEAR(obs[122], 1.0, 1e-6);  // straight ahead: cos 1
}

TEST(ObservationTest, RobotToTheLeftHasPositiveBearing) {
  // Self faces +y (yaw pi/2); its left is -x. A robot at (-2, 0) is at bearing +pi/2.
  const RobotView self = At(0, 0, 0, kPi / 2);
  const auto left = MakeObservation(self, std::vector<RobotView>{At(1, -2, 0)}, {});
  EXPECT_NEAR(left[121], 1.0, 1e-6);
  EXPECT_NEAR(left[122], 0.0, 1e-6);
  const auto right = MakeObservation(self, std::vector<RobotView>{At(1, 2, 0)}, {});
  EXPECT_NEAR(right[121], -1.0, 1e-6);
}

TEST(ObservationTest, EndsWithSinAndCosOfOwnHeading) {
  const auto obs = MakeObservation(At(0, 0, 0, -kPi / 6), {}, ObservationConfig{});
  EXPECT_NEAR(obs[obs.size() - 2], -0.5, 1e-6);
  EXPECT_NEAR(obs[obs.size() - 1], std::sqrt(3.0) / 2.0, 1e-6);
}

TEST(ObservationTest, IsDeterministic) {
  const LaserScan scan = Scan720([](int i) { return 1.0 + (i % 7) * 0.3; });
  RobotView self = At(0, 1, 2, 0.3);
  self.scan = &scan;
  const std::vector<RobotView> others = {At(2, 4, 2), At(1, -1, 0)};
  EXPECT_EQ(MakeObservation(self, others, {}), MakeObservation(self, others, {}));
}

}  // namespace
}  // namespace vorex
