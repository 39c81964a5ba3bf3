#include "cli/paired_stats.h"

#include <gtest/gtest.h>

#include <vector>

namespace vorex {
namespace {

TEST(PairedStatsTest, AConstantDifferenceGivesAnIntervalOfExactlyThatValue) {
  const std::vector<double> d(17, -3.7);
  const MeanInterval ci = BootstrapMeanInterval(d);
  EXPECT_EQ(ci.n, 17);
  EXPECT_DOUBLE_EQ(ci.mean, -3.7);
  EXPECT_EQ(ci.lo, ci.mean);
  EXPECT_EQ(ci.hi, ci.mean);
  EXPECT_TRUE(ci.ExcludesZero());
}

TEST(PairedStatsTest, ASymmetricZeroMeanSampleHasZeroInsideItsInterval) {
  const std::vector<double> d = {-5.0, -3.0, -1.0, -0.5, 0.5, 1.0, 3.0, 5.0};
  const MeanInterval ci = BootstrapMeanInterval(d);
  EXPECT_DOUBLE_EQ(ci.mean, 0.0);
  EXPECT_LT(ci.lo, 0.0);
  EXPECT_GT(ci.hi, 0.0);
  EXPECT_FALSE(ci.ExcludesZero());
  // The interval of a mean is narrower than the sample's range.
  EXPECT_GT(ci.lo, -5.0);
  EXPECT_LT(ci.hi, 5.0);
}

TEST(PairedStatsTest, AClearShiftExcludesZero) {
  const std::vector<double> d = {8.0, 10.0, 12.0, 9.0, 11.0, 10.5, 9.5, 10.0};
  const MeanInterval ci = BootstrapMeanInterval(d);
  EXPECT_GT(ci.lo, 8.0);
  EXPECT_LT(ci.hi, 12.0);
  EXPECT_TRUE(ci.ExcludesZero());
}

TEST(PairedStatsTest, TheSameSeedGivesTheSameInterval) {
  const std::vector<double> d = {1.0, -2.0, 4.0, 0.5, 3.0, -1.5, 2.0};
  const MeanInterval a = BootstrapMeanInterval(d), b = BootstrapMeanInterval(d);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  BootstrapOptions other;
  other.seed = 2;
  const MeanInterval c = BootstrapMeanInterval(d, other);
  EXPECT_EQ(a.mean, c.mean);
  EXPECT_LE(c.lo, c.mean);
  EXPECT_GE(c.hi, c.mean);
}

TEST(PairedStatsTest, AnEmptySampleIsAllZeros) {
  const MeanInterval ci = BootstrapMeanInterval({});
  EXPECT_EQ(ci.n, 0);
  EXPECT_EQ(ci.lo, 0.0);
  EXPECT_EQ(ci.hi, 0.0);
}

}  // namespace
}  // namespace vorex
