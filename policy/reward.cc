#include "policy/reward.h"

#include <algorithm>

namespace vorex {
namespace {

// How many of "points" lie strictly closer than "threshold" [m] to "p", at most "cap".
int CountWithin(std::span<const Point2> points, Point2 p, double threshold, int cap) {
  int n = 0;
  for (const Point2& q : points) {
    if (n >= cap) break;
    if (Distance(p, q) < threshold) ++n;
  }
  return n;
}

}  // namespace

RewardTerms ComputeReward(const RewardInputs& inputs, const RewardConfig& config) {
  RewardTerms terms;
  const double c = inputs.coverage_after;
  terms.k = c < config.k_switch_coverage ? config.k0 - config.dk0 : config.k0 + config.dk0;
  terms.mapping = terms.k * (c - inputs.coverage_before) - config.c0;
  const int cap = std::max(0, config.max_proximity_count);
  terms.n1 = CountWithin(inputs.own_past_targets, inputs.next_target, config.d1, cap);
  terms.n2 = CountWithin(inputs.others_next_targets, inputs.next_target, config.d2, cap);
  terms.proximity = terms.n1 * config.p1 + terms.n2 * config.p2;
  terms.completion = c >= config.c_target ? config.rc_base * c / config.c_target : 0.0;
  terms.time_step = -config.r0;
  terms.total = terms.mapping + terms.proximity + terms.completion + terms.time_step;
  return terms;
}

}  // namespace vorex
