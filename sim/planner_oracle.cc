#include "sim/planner_oracle.h"

namespace vorex {

PlannerOracleParams ParsePlannerOracleParams(std::string_view spec) {
  return ParseJointPlannerParams(spec, kPlannerOracleStrategyName);
}

PlannerOracleStrategy::PlannerOracleStrategy(const World& world, PlannerOracleParams params)
    : world_(&world), planner_(params) {}

void PlannerOracleStrategy::Reset(uint64_t /*seed*/) { planner_.Reset(); }

std::vector<DecisionRecord> PlannerOracleStrategy::Decide(const DecisionContext& context,
                                                          Deadline deadline) {
  // The truth does not change: its model (and the travel-cost fields on it) is built once.
  return planner_.Plan(world_->truth(), /*same_model=*/true, context, deadline);
}

}  // namespace vorex
