#pragma once
// The evaluation-only strategies that see the ground truth: `oracle` (greedy viewpoints,
// sim/oracle_strategy.h), `planner` (joint rounds with a lookahead, sim/planner_oracle.h) and
// `peek` (joint told the true walls next to the known space, sim/wall_peek.h).
// `vorex sim` and `vorex eval` build them with the episode's World; `vorexd`, which has no
// ground truth, refuses every name IsGroundTruthStrategy accepts. Header-only on purpose: the
// daemon asks the question without linking the simulator.

#include <memory>
#include <string_view>

#include "policy/strategy.h"

namespace vorex {

class World;

// The name before the first ':' ("planner:rounds=1" is the planner).
inline std::string_view GroundTruthStrategyBase(std::string_view name) {
  return name.substr(0, name.find(':'));
}

// True for "oracle", and for "planner" and "peek" (sim/wall_peek.h) with or without
// ":key=value" parameters.
inline bool IsGroundTruthStrategy(std::string_view name) {
  const std::string_view base = GroundTruthStrategyBase(name);
  return base == "oracle" || base == "planner" || base == "peek";
}

// Throws std::invalid_argument naming what is wrong with "name" (IsGroundTruthStrategy must
// hold): a parameter the strategy does not know or a bad value.
void CheckGroundTruthStrategy(std::string_view name);

// The strategy "name" (IsGroundTruthStrategy must hold) seeing "world", which must outlive
// it. Throws std::invalid_argument naming a bad parameter (the oracle takes none).
std::unique_ptr<Strategy> MakeGroundTruthStrategy(std::string_view name, const World& world);

}  // namespace vorex
