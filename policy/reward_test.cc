#include "policy/reward.h"

#include <gtest/gtest.h>

#include <vector>

namespace vorex {
namespace {

// A config with every term but the one under test switched off.
RewardConfig Only() {
  RewardConfig c;
  c.c0 = 0.0;
  c.p1 = 0.0;
  c.p2 = 0.0;
  c.rc_base = 0.0;
  c.r0 = 0.0;
  return c;
}

RewardInputs Coverage(double before, double after) {
  RewardInputs in;
  in.coverage_before = before;
  in.coverage_after = after;
  return in;
}

TEST(RewardTest, MappingRewardUsesLowWeightBelowHalfCoverage) {
  const RewardTerms t = ComputeReward(Coverage(0.10, 0.12), Only());
  EXPECT_DOUBLE_EQ(t.k, 80.0);
  EXPECT_NEAR(t.mapping, 80.0 * 0.02, 1e-12);
  EXPECT_NEAR(t.total, t.mapping, 1e-12);
}

TEST(RewardTest, MappingWeightSwitchesAtExactlyHalfCoverage) {
  const RewardConfig config = Only();
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.45, 0.4999), config).k, 80.0);
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.45, 0.5), config).k, 120.0);
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.45, 0.6), config).k, 120.0);
  EXPECT_NEAR(ComputeReward(Coverage(0.55, 0.6), config).mapping, 120.0 * 0.05, 1e-12);
}

TEST(RewardTest, MappingBiasIsSubtractedEveryStep) {
  RewardConfig config = Only();
  config.c0 = 0.1;
  const RewardTerms t = ComputeReward(Coverage(0.2, 0.2), config);
  EXPECT_DOUBLE_EQ(t.mapping, -0.1);
  EXPECT_DOUBLE_EQ(t.total, -0.1);
}

TEST(RewardTest, ProximityCountsOwnPastTargetsStrictlyWithinD1) {
  RewardConfig config = Only();
  config.p1 = -1.0;
  config.max_proximity_count = 10;
  const std::vector<Point2> past = {{0.999, 0.0}, {1.0, 0.0}, {0.0, -0.5}, {3.0, 3.0}};
  RewardInputs in = Coverage(0.3, 0.3);
  in.next_target = {0.0, 0.0};
  in.own_past_targets = past;
  const RewardTerms t = ComputeReward(in, config);
  EXPECT_EQ(t.n1, 2);  // 0.999 m and 0.5 m; exactly d1 = 1 m does not count
  EXPECT_EQ(t.n2, 0);
  EXPECT_DOUBLE_EQ(t.proximity, -2.0);
  EXPECT_DOUBLE_EQ(t.total, -2.0);
}

TEST(RewardTest, ProximityCountsOtherRobotsTargetsStrictlyWithinD2) {
  RewardConfig config = Only();
  config.p2 = -2.0;
  config.max_proximity_count = 10;
  const std::vector<Point2> others = {{1.0, 1.0}, {0.0, 2.0}, {-1.999, 0.0}};
  RewardInputs in = Coverage(0.3, 0.3);
  in.next_target = {0.0, 0.0};
  in.others_next_targets = others;
  const RewardTerms t = ComputeReward(in, config);
  EXPECT_EQ(t.n1, 0);
  EXPECT_EQ(t.n2, 2);  // 1.41 m and 1.999 m; exactly d2 = 2 m does not count
  EXPECT_DOUBLE_EQ(t.proximity, -4.0);
}

TEST(RewardTest, ProximitySumsBothCounts) {
  const std::vector<Point2> past = {{0.5, 0.0}};
  const std::vector<Point2> others = {{1.5, 0.0}};
  RewardInputs in = Coverage(0.3, 0.3);
  in.own_past_targets = past;
  in.others_next_targets = others;
  const RewardTerms t = ComputeReward(in, RewardConfig{});
  EXPECT_EQ(t.n1, 1);
  EXPECT_EQ(t.n2, 1);
  EXPECT_DOUBLE_EQ(t.proximity, -3.0);
}

TEST(RewardTest, ProximityCountsAtMostOneRevisitAndOneCrowdingPerStepByDefault) {
  // Twenty earlier targets at the start and three partners' targets nearby: the unbounded
  // counts would give 20 * p1 + 3 * p2 = -26; the default cap gives p1 + p2.
  const std::vector<Point2> past(20, Point2{0.2, 0.0});
  const std::vector<Point2> others = {{0.5, 0.0}, {0.0, 1.0}, {-1.0, 0.0}};
  RewardInputs in = Coverage(0.3, 0.3);
  in.own_past_targets = past;
  in.others_next_targets = others;
  const RewardConfig config;
  const RewardTerms t = ComputeReward(in, config);
  EXPECT_EQ(t.n1, 1);
  EXPECT_EQ(t.n2, 1);
  EXPECT_DOUBLE_EQ(t.proximity, config.p1 + config.p2);
}

TEST(RewardTest, CompletionPaysOnlyFromTargetCoverage) {
  RewardConfig config = Only();
  config.rc_base = 50.0;
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.85, 0.8999), config).completion, 0.0);
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.85, 0.9), config).completion, 50.0);
  EXPECT_NEAR(ComputeReward(Coverage(0.85, 0.99), config).completion, 55.0, 1e-12);
}

TEST(RewardTest, TimeStepPenaltyIsConstant) {
  RewardConfig config = Only();
  config.r0 = 0.5;
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.0, 0.0), config).time_step, -0.5);
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.7, 0.8), config).time_step, -0.5);
  EXPECT_DOUBLE_EQ(ComputeReward(Coverage(0.0, 0.0), config).total, -0.5);
}

TEST(RewardTest, TotalIsTheSumOfTheTermsWithDefaults) {
  const std::vector<Point2> past = {{0.2, 0.0}};
  RewardInputs in = Coverage(0.88, 0.92);
  in.own_past_targets = past;
  const RewardTerms t = ComputeReward(in, RewardConfig{});
  EXPECT_NEAR(t.mapping, 120.0 * 0.04 - 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(t.proximity, -1.0);
  EXPECT_NEAR(t.completion, 50.0 * 0.92 / 0.9, 1e-12);
  EXPECT_DOUBLE_EQ(t.time_step, -0.5);
  EXPECT_NEAR(t.total, t.mapping + t.proximity + t.completion + t.time_step, 1e-12);
}

}  // namespace
}  // namespace vorex
