#pragma once
// The wall peek: an evaluation-only strategy that bounds what a model of unknown space could
// give the round search. It is `joint` (policy/joint_planner.h) on the merged map's optimistic
// model, except that every unknown cell within "band" metres of a known cell takes the ground
// truth's wall, where there is one: what a perfect wall predictor (policy/wall_prediction.h)
// with that band would tell the search. Never served by vorexd (sim/truth_strategies.h).

#include <string_view>

#include "policy/joint_planner.h"
#include "policy/strategy.h"
#include "sim/world.h"

namespace vorex {

inline constexpr std::string_view kWallPeekStrategyName = "peek";

struct WallPeekParams {
  double band_m = 1.0;  // [m], > 0
  JointPlannerParams joint = JointStrategy::DefaultParams();
};

// "peek[:band=M][:joint's keys]". Throws std::invalid_argument naming the bad key or value.
WallPeekParams ParseWallPeekParams(std::string_view spec);

// The optimistic model of "map" (OptimisticModel) with the walls of "truth" (same geometry) on
// every unknown cell at most "band_m" (8-connected steps of a cell) from a known one.
OccupancyGrid WallPeekModel(const OccupancyGrid& map, const OccupancyGrid& truth, double band_m);

class WallPeekStrategy final : public Strategy {
 public:
  // "world" must outlive the strategy; the merged maps must have its geometry.
  WallPeekStrategy(const World& world, WallPeekParams params);
  std::string_view Name() const override { return kWallPeekStrategyName; }
  void Reset(uint64_t seed) override;
  std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline deadline) override;

 private:
  const World* world_;
  WallPeekParams params_;
  JointPlanner planner_;
  OccupancyGrid model_;
};

}  // namespace vorex
