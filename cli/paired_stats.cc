#include "cli/paired_stats.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace vorex {
namespace {

// The mean of get(0) ... get(n - 1), summed in that order.
template <typename Get>
double MeanOf(size_t n, Get&& get) {
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) sum += get(i);
  return sum / static_cast<double>(n);
}

// The "q" quantile of sorted "v", linear between order statistics.
double Quantile(const std::vector<double>& v, double q) {
  const double at = q * static_cast<double>(v.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(at));
  const size_t above = std::min(below + 1, v.size() - 1);
  const double frac = at - static_cast<double>(below);
  if (v[above] == v[below]) return v[below];
  return v[below] + frac * (v[above] - v[below]);
}

}  // namespace

MeanInterval BootstrapMeanInterval(std::span<const double> differences,
                                   const BootstrapOptions& options) {
  MeanInterval result;
  const size_t n = differences.size();
  if (n == 0) return result;
  result.n = static_cast<int>(n);
  result.mean = MeanOf(n, [&](size_t i) { return differences[i]; });
  if (options.resamples <= 0) {
    result.lo = result.hi = result.mean;
    return result;
  }
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  std::vector<double> means(static_cast<size_t>(options.resamples));
  for (double& m : means) m = MeanOf(n, [&](size_t) { return differences[pick(rng)]; });
  std::sort(means.begin(), means.end());
  const double tail = 0.5 * (1.0 - options.confidence);
  result.lo = Quantile(means, tail);
  result.hi = Quantile(means, 1.0 - tail);
  return result;
}

}  // namespace vorex
