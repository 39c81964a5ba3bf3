#pragma once
// The Prior-Guided Adaptive Hybrid Reward (PGAHR) of the paper, section 3.2.4: per robot and
// decision step, R = R_m + R_p + R_c + R_ts.

#include <span>

#include "core/pose.h"

namespace vorex {

// Every PGAHR constant. Coverage C is a fraction in [0, 1] of the explorable area (the paper's
// "exploration rate"); the paper gives no values, so these are chosen for the built-in worlds,
// where a decision step typically adds 0.5 % to 5 % of coverage.
struct RewardConfig {
  // R_m = k * (C(t) - C(t-1)) - C0, with k = k0 - dk0 while C(t) < 0.5 and k0 + dk0 from 0.5 on.
  // k0 = 100 makes one percentage point of new coverage worth 1, so a typical step's reward is
  // of order 1 to 5, the same scale as the penalties below. dk0 = 20 (k = 80, then 120): gains
  // shrink as the map fills, and the higher weight late keeps the last frontiers worth the trip
  // instead of letting the step penalty dominate (the paper's "avoid local optima").
  double k0 = 100.0;
  double dk0 = 20.0;
  // The bias C0, subtracted every step: a step must add more than C0 / k (about 0.1 %) of the
  // map to be worth anything, so the policy does not learn to creep.
  double c0 = 0.1;
  // The coverage at which k switches from k0 - dk0 to k0 + dk0 (inclusive: at exactly 50 % the
  // higher weight applies, as "C >= C_target" does for the completion reward).
  double k_switch_coverage = 0.5;

  // R_p = n1 * p1 + n2 * p2. n1: the robot's earlier targets closer than d1 [m] to its next
  // target (strictly); 1 m is about the footprint plus inflation, so a target that near an old
  // one sees almost nothing new. n2: the other robots' next targets closer than d2 [m]; 2 m,
  // wider, since two robots at nearby targets both scan the same 5 m disc and may block each
  // other in a corridor. Penalties are negative; a crowding target costs twice a revisit.
  double d1 = 1.0;  // [m]
  double p1 = -1.0;
  double d2 = 2.0;  // [m]
  double p2 = -2.0;
  // The most n1 and n2 may each count in one step. The paper counts every earlier target
  // within d1, without a bound; over a 20-step episode a robot's own targets pile up near its
  // start, so the count grew with the episode (returns of -190 to -240) and drowned R_m. With a
  // cap of 1 each term says only "this target revisits" and "this target crowds a partner", and
  // R_p stays within [p1 + p2, 0] per step.
  int max_proximity_count = 1;

  // R_c = rc_base * C / C_target once C >= C_target, else 0. The base of 50 is about ten
  // typical steps' exploration reward: reaching the target clearly pays, without swamping
  // the shaping terms in the critic's targets. C_target = 0.9, the paper's episode goal.
  double rc_base = 50.0;
  double c_target = 0.9;

  // R_ts = -R_0 every step, R_0 > 0: every extra step costs, so fewer steps is better. 0.5 is
  // half a percentage point of new coverage at k0.
  double r0 = 0.5;
};

struct RewardInputs {
  double coverage_before = 0.0;  // C(t-1), fraction in [0, 1]
  double coverage_after = 0.0;   // C(t), fraction in [0, 1]
  Point2 next_target;            // [m] the robot's target chosen at this step
  // [m] The robot's own earlier targets, not including "next_target".
  std::span<const Point2> own_past_targets;
  // [m] The other robots' next targets (chosen at this step or in progress).
  std::span<const Point2> others_next_targets;
};

// Every term of one step's reward, and their sum.
struct RewardTerms {
  double k = 0.0;           // the R_m weight in use
  double mapping = 0.0;     // R_m
  int n1 = 0;               // own earlier targets within d1, at most max_proximity_count
  int n2 = 0;               // other robots' next targets within d2, at most max_proximity_count
  double proximity = 0.0;   // R_p
  double completion = 0.0;  // R_c
  double time_step = 0.0;   // R_ts = -R_0
  double total = 0.0;       // R_m + R_p + R_c + R_ts
};

RewardTerms ComputeReward(const RewardInputs& inputs, const RewardConfig& config);

}  // namespace vorex
