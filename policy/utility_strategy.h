#pragma once
// Multi-criteria frontier selection (Basilico and Amigoni 2011), for each asking robot. Each
// reachable frontier goal is rated on three criteria, each normalised across the candidates
// of that robot to [0, 1], and combined by a weighted sum (the additive special case of their
// Choquet integral, i.e. criteria taken as independent):
//   u = w_gain * gain / max(gain)
//     + w_distance * (1 - (d - min d) / (max d - min d))
//     - w_overlap * proximity / max(proximity)
// with "gain" the unknown area [m^2] visible from the goal within "sensor_range" (ray
// sampled, information_gain.h), "d" the path cost [m] from the robot, and "proximity" =
// max over other robots' goals g of max(0, 1 - |goal - g| / (2 * sensor_range)): how much the
// two sensor discs would overlap. The max-utility untaken frontier wins (taken ones only when
// no untaken one is left).

#include "policy/strategy.h"

namespace vorex {

struct UtilityStrategyParams {
  double sensor_range = 5.0;  // [m], the LiDAR's range (paper, section 4.1)
  int gain_rays = 72;         // rays per gain estimate
  double w_gain = 0.4;
  double w_distance = 0.4;
  double w_overlap = 0.2;
};

class UtilityStrategy final : public Strategy {
 public:
  explicit UtilityStrategy(UtilityStrategyParams params = {}) : params_(params) {}

  std::string_view Name() const override { return "utility"; }
  // Deterministic and stateless: the seed is unused.
  void Reset(uint64_t /*seed*/) override {}
  std::vector<GoalDecision> Decide(const DecisionContext& context) override;

 private:
  UtilityStrategyParams params_;
};

}  // namespace vorex
