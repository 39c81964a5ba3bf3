#include "sim/truth_strategies.h"

#include <stdexcept>
#include <string>

#include "sim/oracle_strategy.h"
#include "sim/planner_oracle.h"
#include "sim/wall_peek.h"

namespace vorex {

void CheckGroundTruthStrategy(std::string_view name) {
  const std::string_view base = GroundTruthStrategyBase(name);
  if (base == kOracleStrategyName) {
    if (name != base) {
      throw std::invalid_argument("oracle takes no parameters: \"" + std::string(name) + "\"");
    }
  } else if (base == kWallPeekStrategyName) {
    ParseWallPeekParams(name);
  } else if (base == kPlannerOracleStrategyName) {
    ParsePlannerOracleParams(name);
  } else {
    throw std::invalid_argument("not a ground-truth strategy: \"" + std::string(name) + "\"");
  }
}

std::unique_ptr<Strategy> MakeGroundTruthStrategy(std::string_view name, const World& world) {
  CheckGroundTruthStrategy(name);
  if (GroundTruthStrategyBase(name) == kOracleStrategyName) {
    return std::make_unique<OracleStrategy>(world);
  }
  if (GroundTruthStrategyBase(name) == kWallPeekStrategyName) {
    return std::make_unique<WallPeekStrategy>(world, ParseWallPeekParams(name));
  }
  return std::make_unique<PlannerOracleStrategy>(world, ParsePlannerOracleParams(name));
}

}  // namespace vorex
