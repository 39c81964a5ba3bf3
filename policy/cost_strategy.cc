#include "policy/cost_strategy.h"

#include <cmath>

#include "policy/exploration_snapshot.h"

namespace vorex {

void CostStrategy::Reset(uint64_t /*seed*/) {
  blacklist_.clear();
  progress_.clear();
}

void CostStrategy::OnOutcome(RobotId /*robot*/, Point2 target, GoalStatus status) {
  if (status != GoalStatus::kReached && status != GoalStatus::kActive) {
    blacklist_.push_back(target);
  }
}

bool CostStrategy::WithinTolerance(Point2 a, Point2 b, double resolution) const {
  const double tolerance = params_.blacklist_tolerance_cells * resolution;
  return std::abs(a.x - b.x) < tolerance && std::abs(a.y - b.y) < tolerance;
}

bool CostStrategy::Blacklisted(Point2 p, double resolution) const {
  for (const Point2 b : blacklist_) {
    if (WithinTolerance(p, b, resolution)) return true;
  }
  return false;
}

std::vector<DecisionRecord> CostStrategy::Decide(const DecisionContext& context,
                                                 Deadline deadline) {
  SnapshotOptions options;
  options.reachability_only = true;  // reads no path cost
  const ExplorationSnapshot snapshot = MakeExplorationSnapshot(context, options);
  const GridGeometry& geometry = context.map.geometry();
  const double res = geometry.resolution();
  const int64_t known_cells = context.map.CountKnown();
  TakenGoals taken(context);
  std::vector<DecisionRecord> decisions;
  const size_t n = snapshot.candidates.size();
  for (size_t r = 0; r < context.robots.size(); ++r) {
    const RobotView& view = context.robots[r];
    if (!view.needs_goal) continue;
    if (deadline.Expired()) return CompleteOutOfTime(context, std::move(decisions));
    const RobotField& robot = snapshot.robots[r];
    std::vector<double> score(n);
    std::vector<char> reachable(n), is_taken(n);
    for (size_t i = 0; i < n; ++i) {
      const FrontierCandidate& c = snapshot.candidates[i];
      const Frontier& f = snapshot.frontiers[c.frontier_index];
      reachable[i] = robot.Reachable(c.goal_cell);
      const double min_distance = MinDistanceToCells(geometry, robot.position, f.cells);
      const double cost =
          params_.potential_scale * min_distance * res - params_.gain_scale * f.size() * res;
      score[i] = -cost;
      is_taken[i] = taken.IsTaken(view.id, c.goal, &f, geometry);
    }
    Progress& progress = progress_[view.id];
    std::optional<Point2> target;
    // A target re-chosen too often without progress is blacklisted and the choice made again
    // (at most once per robot and call: a fresh target starts a fresh progress record).
    for (bool retry = true; retry;) {
      retry = false;
      std::vector<char> eligible(n);
      for (size_t i = 0; i < n; ++i) {
        eligible[i] = reachable[i] && !Blacklisted(snapshot.candidates[i].goal, res);
      }
      const auto best = PickBest(score, eligible, is_taken);
      target.reset();
      if (!best) break;
      target = snapshot.candidates[*best].goal;
      const bool same_goal =
          progress.last_target && WithinTolerance(*target, *progress.last_target, res);
      if (!same_goal || known_cells > progress.known_cells) {
        progress = Progress{target, known_cells, 0};
      } else if (++progress.repeats >= params_.max_repeats_without_progress) {
        blacklist_.push_back(*target);
        progress = Progress{};
        retry = true;
      }
    }
    if (target) taken.Add(view.id, *target);
    decisions.push_back(RecordFor(view, target));
  }
  return decisions;
}

}  // namespace vorex
