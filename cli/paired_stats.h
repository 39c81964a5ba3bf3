#pragma once
// Paired comparisons for `vorex eval --compare`: the mean of per-seed differences between two
// strategies run on the same seeds and world, with a percentile bootstrap confidence interval.

#include <cstdint>
#include <span>

namespace vorex {

struct BootstrapOptions {
  int resamples = 10000;
  double confidence = 0.95;  // (0, 1)
  uint64_t seed = 1;         // the same seed gives the same interval
};

struct MeanInterval {
  double mean = 0.0;  // the sample mean of the differences
  double lo = 0.0;    // the interval's bounds; lo <= hi
  double hi = 0.0;
  int n = 0;  // the sample size

  // The interval lies entirely above or below zero.
  bool ExcludesZero() const { return lo > 0.0 || hi < 0.0; }
};

// The mean of "differences" and its percentile bootstrap interval: "resamples" means of
// samples of the same size drawn with replacement; the bounds are their (1 - confidence) / 2
// and (1 + confidence) / 2 quantiles (linear interpolation between order statistics).
// Deterministic in options.seed. An empty sample gives all zeros with n = 0.
MeanInterval BootstrapMeanInterval(std::span<const double> differences,
                                   const BootstrapOptions& options = {});

}  // namespace vorex
