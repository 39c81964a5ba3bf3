#include "policy/observation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace vorex {
namespace {

constexpr double kPi = std::numbers::pi;

RobotView At(RobotId id, double x, double y, double yaw = 0.0) {
  RobotView view;
  view.id = id;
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

TEST(ObservationTest, SubsamplesEverySixthBeamFromBeamZero) {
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

TEST(ObservationTest, NormalisesRangesToUnitIntervalByRangeMax) {
  const LaserScan scan = Scan720([](int i) {
    if (i == 0) return 2.5;
    if (i == 6) return 7.0;  // beyond range_max
    if (i == 12) return static_cast<double>(NAN);
    if (i == 18) return static_cast<double>(INFINITY);
    if (i == 24) return -1.0;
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
