#pragma once
// The planner oracle: an evaluation-only strategy that sees the ground truth and plans the
// sync round jointly, with a lookahead: the joint round planner (policy/joint_planner.h) on
// the truth instead of the merged map. It is a stronger, non-greedy bound than `oracle`
// (which picks each robot's best gain per second on its own): what a strategy could reach
// with perfect knowledge of the world and a few rounds of planning. Never served by vorexd
// (sim/truth_strategies.h); `vorex sim` and `vorex eval` build it with the episode's World.
// Its model (see policy/joint_planner.h) is the world's truth, built once per episode, so
// travel-cost fields stay cached across the episode's decisions.

#include <cstdint>
#include <string_view>
#include <vector>

#include "policy/joint_planner.h"
#include "policy/strategy.h"
#include "sim/world.h"

namespace vorex {

inline constexpr std::string_view kPlannerOracleStrategyName = "planner";

using PlannerOracleParams = JointPlannerParams;

// The parameters of "planner[:key=value...]" (ParseJointPlannerParams with the planner's
// defaults: two simulated rounds after the decided one). Throws std::invalid_argument naming
// the bad key or value.
PlannerOracleParams ParsePlannerOracleParams(std::string_view spec);

class PlannerOracleStrategy final : public Strategy {
 public:
  // "world" must outlive the strategy, and the merged map of every DecisionContext must have
  // the world's geometry (as the in-process coordinator's does).
  explicit PlannerOracleStrategy(const World& world, PlannerOracleParams params = {});

  std::string_view Name() const override { return kPlannerOracleStrategyName; }
  // Drops the episode's caches (the explorable area, travel-cost fields); the seed is unused.
  void Reset(uint64_t seed) override;
  // A robot gets no target (nullopt) when no reachable viewpoint reveals min_gain.
  std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline deadline) override;

  // Decisions so far and the joint assignments they simulated (for tests and profiles).
  int64_t decisions() const { return planner_.decisions(); }
  int64_t assignments_simulated() const { return planner_.assignments_simulated(); }

 private:
  const World* world_;
  JointPlanner planner_;
};

}  // namespace vorex
