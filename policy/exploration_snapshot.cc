#include "policy/exploration_snapshot.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

#include "core/thread_pool.h"

namespace vorex {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Calls "visit(Cell)" for every in-grid cell whose centre lies within "radius" [m] of "p".
template <typename Visit>
void ForEachCellInDisc(const GridGeometry& geometry, Point2 p, double radius, Visit&& visit) {
  const CellBox box = geometry.BoxAround(p, radius);
  const double r2 = radius * radius;
  for (int y = box.y0; y < box.y1; ++y) {
    for (int x = box.x0; x < box.x1; ++x) {
      const Cell c{x, y};
      const Point2 d = geometry.CenterOf(c) - p;
      if (Dot(d, d) <= r2) visit(c, Dot(d, d));
    }
  }
}

// The in-disc cell satisfying "accept" nearest to "p"; ties to the lower row-major index
// (the scan order).
template <typename Accept>
std::optional<Cell> NearestCellInDisc(const GridGeometry& geometry, Point2 p, double radius,
                                      Accept&& accept) {
  std::optional<Cell> best;
  double best_d2 = kInfinity;
  ForEachCellInDisc(geometry, p, radius, [&](Cell c, double d2) {
    if (d2 < best_d2 && accept(c)) {
      best = c;
      best_d2 = d2;
    }
  });
  return best;
}

}  // namespace

double RobotField::PathCost(Cell c) const {
  const float v = field.Cost(c);
  return std::isfinite(v) ? static_cast<double>(v) : kInfinity;
}

PlanOptions ExplorationPlanOptions() {
  PlanOptions options;
  options.allow_unknown = false;
  return options;
}

std::optional<Cell> NearestTraversableCell(const OccupancyGrid& map, const Costmap& costmap,
                                           Point2 p, double max_radius) {
  const GridGeometry& geometry = map.geometry();
  if (const auto own = geometry.CellOf(p);
      own && costmap.IsTraversable(*own, false) && map.IsFree(*own)) {
    return own;
  }
  return NearestCellInDisc(geometry, p, max_radius, [&](Cell c) {
    return costmap.IsTraversable(c, false) && map.IsFree(c);
  });
}

bool IsTargetCell(const OccupancyGrid& map, const Costmap& costmap, Cell c) {
  return map.At(c) == kFree && costmap.IsTraversable(c, false);
}

std::optional<Cell> NearestReachableCell(const OccupancyGrid& map, const Costmap& costmap,
                                         const RobotField& robot, Point2 p, double max_radius) {
  if (!robot.computed()) return std::nullopt;
  return NearestCellInDisc(map.geometry(), p, max_radius, [&](Cell c) {
    return robot.Reachable(c) && IsTargetCell(map, costmap, c);
  });
}

double MinDistanceToCells(const GridGeometry& geometry, Point2 p, std::span<const Cell> cells) {
  double best2 = kInfinity;
  for (const Cell c : cells) {
    const Point2 d = geometry.CenterOf(c) - p;
    best2 = std::min(best2, Dot(d, d));
  }
  return std::sqrt(best2);
}

bool NearFailedTarget(const DecisionContext& context, Point2 goal, double radius) {
  return std::any_of(context.failed_targets.begin(), context.failed_targets.end(),
                     [&](Point2 t) { return Distance(t, goal) < radius; });
}

ExplorationSnapshot MakeExplorationSnapshot(const DecisionContext& context,
                                            const SnapshotOptions& options) {
  ExplorationSnapshot snapshot;
  const PlanOptions plan = ExplorationPlanOptions();
  if (context.components != nullptr) {
    assert(context.components->geometry().size() == context.costmap.geometry().size());
    snapshot.components = context.components;
  } else {
    snapshot.own_components = std::make_unique<TraversableComponents>(context.costmap, plan);
    snapshot.components = snapshot.own_components.get();
  }
  std::vector<Cell> starts;
  std::vector<size_t> with_field;  // robots whose field is made
  snapshot.robots.reserve(context.robots.size());
  for (const RobotView& view : context.robots) {
    RobotField robot;
    robot.id = view.id;
    robot.position = view.pose.position();
    robot.start = NearestTraversableCell(context.map, context.costmap, robot.position,
                                         options.start_snap_radius);
    if (robot.start) {
      starts.push_back(*robot.start);
      if (options.fields_for_all_robots || view.needs_goal) {
        snapshot.components->Label(*robot.start);  // here, before any field reads the labels
        with_field.push_back(snapshot.robots.size());
      }
    }
    snapshot.robots.push_back(std::move(robot));
  }
  for (const size_t r : with_field) {
    RobotField& robot = snapshot.robots[r];
    if (options.reachability_only) {
      robot.components = snapshot.components;
      robot.component = snapshot.components->ComponentOf(*robot.start);
      continue;
    }
    robot.field = LazyDistanceField(context.costmap, *robot.start, plan, snapshot.components);
  }
  snapshot.frontiers = FindFrontiers(context.map, context.costmap, starts, options.frontier);
  const GridGeometry& geometry = context.map.geometry();
  for (int i = 0; i < static_cast<int>(snapshot.frontiers.size()); ++i) {
    const Frontier& f = snapshot.frontiers[i];
    if (!f.nearest_reachable) continue;
    std::optional<Cell> goal_cell = f.nearest_reachable;
    if (!IsTargetCell(context.map, context.costmap, *goal_cell)) {
      goal_cell = NearestCellInDisc(geometry, geometry.CenterOf(*goal_cell),
                                    options.goal_snap_radius, [&](Cell c) {
                                      if (!IsTargetCell(context.map, context.costmap, c)) {
                                        return false;
                                      }
                                      for (const RobotField& r : snapshot.robots) {
                                        if (r.Reachable(c)) return true;
                                      }
                                      return false;
                                    });
      if (!goal_cell) continue;
    }
    const Point2 goal = geometry.CenterOf(*goal_cell);
    if (NearFailedTarget(context, goal, options.failed_target_radius)) continue;
    snapshot.candidates.push_back({i, *goal_cell, goal});
  }
  // Completed only now: the candidates above read reachability alone (the components), and
  // without a candidate nothing is worth a whole field.
  if (options.complete_fields && !options.reachability_only && !snapshot.candidates.empty()) {
    ThreadPool::Shared().ParallelFor(
        with_field.size(), [&](size_t k) { snapshot.robots[with_field[k]].field.Complete(); });
  }
  return snapshot;
}

TakenGoals::TakenGoals(const DecisionContext& context, double goal_radius, double cell_radius)
    : goal_radius_(goal_radius), cell_radius_(cell_radius) {
  for (const RobotView& view : context.robots) {
    if (!view.needs_goal && view.goal) entries_.push_back({view.id, *view.goal});
  }
}

void TakenGoals::Add(RobotId robot, Point2 goal) { entries_.push_back({robot, goal}); }

std::vector<Point2> TakenGoals::GoalsOfOthers(RobotId self) const {
  std::vector<Point2> goals;
  for (const Entry& e : entries_) {
    if (e.robot != self) goals.push_back(e.goal);
  }
  return goals;
}

bool TakenGoals::Takes(const Entry& e, Point2 goal, const Frontier* frontier,
                       const GridGeometry& geometry) const {
  return Distance(e.goal, goal) < goal_radius_ ||
         (frontier != nullptr &&
          MinDistanceToCells(geometry, e.goal, frontier->cells) < cell_radius_);
}

bool TakenGoals::IsTaken(RobotId self, Point2 goal, const Frontier* frontier,
                         const GridGeometry& geometry) const {
  if (frontier == nullptr) {  // one distance per goal: nothing worth remembering
    for (const Entry& e : entries_) {
      if (e.robot != self && Takes(e, goal, nullptr, geometry)) return true;
    }
    return false;
  }
  Memo& memo = memo_[frontier];
  if (memo.checked > 0 && (memo.goal.x != goal.x || memo.goal.y != goal.y)) memo = Memo{};
  memo.goal = goal;
  for (; memo.checked < entries_.size(); ++memo.checked) {
    const Entry& e = entries_[memo.checked];
    if (Takes(e, goal, frontier, geometry)) memo.taken_by.push_back(e.robot);
  }
  return std::any_of(memo.taken_by.begin(), memo.taken_by.end(),
                     [self](RobotId r) { return r != self; });
}

namespace {

// The search radius [m] NearestFrontierGoal starts from; it doubles until it holds the answer.
constexpr double kFirstGrowRadius = 2.0;

// Grows "robot"'s field, as NearestFrontierGoal does, until its cheapest settled candidate
// among "eligible" is cheaper (by more than rounding) than every unsettled cell, or the field is
// exhausted; returns that candidate's index (nullopt when none is eligible). Ties go to the
// lower index.
std::optional<size_t> GrowToCheapest(const ExplorationSnapshot& snapshot, const RobotField& robot,
                                     std::span<const char> eligible) {
  const size_t n = snapshot.candidates.size();
  for (double radius = kFirstGrowRadius;; radius *= 2.0) {  // [m]
    robot.field.GrowTo(radius);
    const bool all_settled = robot.field.exhausted();
    std::optional<size_t> best;
    double best_cost = kInfinity;
    for (size_t i = 0; i < n; ++i) {
      if (!eligible[i]) continue;
      const std::optional<float> cost = robot.field.SettledCost(snapshot.candidates[i].goal_cell);
      if (cost && static_cast<double>(*cost) < best_cost) {
        best = i;
        best_cost = *cost;
      }
    }
    if (best && (all_settled || best_cost * (1.0 + 1e-6) + 1e-6 < radius)) return best;
    if (all_settled) return std::nullopt;
  }
}

// Once per snapshot, before the first NearestFrontierGoal: grows every lazy field, on
// ThreadPool::Shared(), as far as the robot's nearest reachable candidate whatever is taken:
// at least as far as NearestFrontierGoal will grow it, so that the sequential calls mostly
// read. How far a field has grown changes none of its costs, so no answer changes.
void PregrowForNearestGoals(const ExplorationSnapshot& snapshot) {
  if (snapshot.fields_pregrown) return;
  snapshot.fields_pregrown = true;
  std::vector<const RobotField*> lazy;
  for (const RobotField& r : snapshot.robots) {
    if (r.computed() && !r.field.exhausted()) lazy.push_back(&r);
  }
  if (lazy.size() < 2) return;
  ThreadPool::Shared().ParallelFor(lazy.size(), [&](size_t k) {
    const RobotField& robot = *lazy[k];
    std::vector<char> eligible(snapshot.candidates.size());
    for (size_t i = 0; i < eligible.size(); ++i) {
      eligible[i] = robot.Reachable(snapshot.candidates[i].goal_cell);
    }
    GrowToCheapest(snapshot, robot, eligible);
  });
}

}  // namespace

std::optional<Point2> NearestFrontierGoal(const ExplorationSnapshot& snapshot,
                                          const RobotField& robot, const TakenGoals& taken,
                                          const GridGeometry& geometry) {
  PregrowForNearestGoals(snapshot);
  const size_t n = snapshot.candidates.size();
  std::vector<char> eligible(n), is_taken(n);
  bool any_untaken = false;
  for (size_t i = 0; i < n; ++i) {
    const FrontierCandidate& c = snapshot.candidates[i];
    eligible[i] = robot.Reachable(c.goal_cell);
    is_taken[i] = taken.IsTaken(robot.id, c.goal, &snapshot.frontiers[c.frontier_index], geometry);
    any_untaken = any_untaken || (eligible[i] && !is_taken[i]);
  }
  // PickBest over -PathCost, preferring untaken candidates, without growing the field past the
  // answer: grow it to a radius, and stop once the cheapest settled candidate of the preferred
  // group is cheaper, by more than rounding, than any cell still unsettled (those cost at
  // least the radius); ties go to the lower index as in PickBest.
  const bool want_taken = !any_untaken;
  std::vector<char> preferred(n);
  for (size_t i = 0; i < n; ++i) {
    preferred[i] = eligible[i] && static_cast<bool>(is_taken[i]) == want_taken;
  }
  const std::optional<size_t> best = GrowToCheapest(snapshot, robot, preferred);
  if (!best) return std::nullopt;  // no eligible candidate
  return snapshot.candidates[*best].goal;
}

std::optional<size_t> PickBest(std::span<const double> score, std::span<const char> eligible,
                               std::span<const char> taken) {
  std::optional<size_t> best_free, best_taken;
  for (size_t i = 0; i < score.size(); ++i) {
    if (!eligible[i]) continue;
    std::optional<size_t>& best = taken[i] ? best_taken : best_free;
    if (!best || score[i] > score[*best]) best = i;
  }
  return best_free ? best_free : best_taken;
}

std::vector<double> NormalizeMinMax(std::span<const double> values, std::span<const char> mask,
                                    double if_constant) {
  double lo = kInfinity, hi = -kInfinity;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!mask[i]) continue;
    lo = std::min(lo, values[i]);
    hi = std::max(hi, values[i]);
  }
  std::vector<double> out(values.size(), 0.0);
  for (size_t i = 0; i < values.size(); ++i) {
    if (!mask[i]) continue;
    out[i] = hi > lo ? (values[i] - lo) / (hi - lo) : if_constant;
  }
  return out;
}

}  // namespace vorex
