#include "policy/utility_strategy.h"

#include <algorithm>
#include <cmath>

#include "policy/exploration_snapshot.h"
#include "policy/information_gain.h"

namespace vorex {

std::vector<GoalDecision> UtilityStrategy::Decide(const DecisionContext& context) {
  const ExplorationSnapshot snapshot = MakeExplorationSnapshot(context);
  const GridGeometry& geometry = context.map.geometry();
  const size_t n = snapshot.candidates.size();
  // The gain of a goal does not depend on the robot: computed once, for goals someone wants.
  std::vector<double> gain(n, -1.0);
  TakenGoals taken(context);
  std::vector<GoalDecision> decisions;
  for (size_t r = 0; r < context.robots.size(); ++r) {
    const RobotView& view = context.robots[r];
    if (!view.needs_goal) continue;
    const RobotField& robot = snapshot.robots[r];
    const std::vector<Point2> others = taken.GoalsOfOthers(view.id);
    std::vector<double> distance(n), proximity(n, 0.0);
    std::vector<char> eligible(n), is_taken(n);
    double max_gain = 0.0, max_proximity = 0.0;
    for (size_t i = 0; i < n; ++i) {
      const FrontierCandidate& c = snapshot.candidates[i];
      distance[i] = robot.PathCost(c.goal_cell);
      eligible[i] = std::isfinite(distance[i]);
      if (!eligible[i]) continue;
      if (gain[i] < 0.0) {
        gain[i] = VisibleUnknownArea(context.map, c.goal, params_.sensor_range, params_.gain_rays);
      }
      for (const Point2 g : others) {
        proximity[i] = std::max(
            proximity[i], std::max(0.0, 1.0 - Distance(c.goal, g) / (2.0 * params_.sensor_range)));
      }
      is_taken[i] = taken.IsTaken(view.id, c.goal, &snapshot.frontiers[c.frontier_index], geometry);
      max_gain = std::max(max_gain, gain[i]);
      max_proximity = std::max(max_proximity, proximity[i]);
    }
    const std::vector<double> distance_n = NormalizeMinMax(distance, eligible, 0.0);
    std::vector<double> utility(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      if (!eligible[i]) continue;
      const double gain_n = max_gain > 0.0 ? gain[i] / max_gain : 0.0;
      const double proximity_n = max_proximity > 0.0 ? proximity[i] / max_proximity : 0.0;
      utility[i] = params_.w_gain * gain_n + params_.w_distance * (1.0 - distance_n[i]) -
                   params_.w_overlap * proximity_n;
    }
    GoalDecision decision{view.id, std::nullopt};
    if (const auto best = PickBest(utility, eligible, is_taken)) {
      decision.target = snapshot.candidates[*best].goal;
      taken.Add(view.id, *decision.target);
    }
    decisions.push_back(decision);
  }
  return decisions;
}

}  // namespace vorex
