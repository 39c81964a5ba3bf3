#pragma once
// Grid path planning on a costmap: A* (8-connected, octile heuristic) and a Dijkstra distance
// field for "distance from here to everywhere".

#include <memory>
#include <optional>
#include <vector>

#include "core/costmap.h"
#include "core/deadline.h"

namespace vorex {

enum class PlanStatus { kFound, kStartBlocked, kGoalBlocked, kNoPath, kDeadline };

struct PlanOptions {
  bool allow_unknown = true;  // may the path cross unknown cells (as Nav2's planners do)
  // Extra path length per unit of cost [m per cost unit per metre travelled]: a step of length
  // l into a cell of cost c costs l * (1 + cost_weight * c). 0 plans the shortest path.
  double cost_weight = 0.01;
  // Unknown cells cost this much when allowed (as a cost value, 0..252).
  int unknown_cost = 50;
  Deadline deadline = Deadline::Never();
};

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<Cell> cells;  // start to goal inclusive when kFound, else empty
  double length_m = 0.0;    // [m], geometric length of the cell path
  double cost_m = 0.0;      // [m], the path's weighted cost (see PlanOptions::cost_weight)
};

// Plans from "start" to "goal" with A*: 8-connected moves (a diagonal move only when both
// orthogonal neighbours it passes are traversable: no corner cutting), octile heuristic
// (admissible and consistent since every step costs at least its length). The path is optimal
// for the cost model; among equal-cost paths the choice is deterministic. Cells are traversable
// as Costmap::IsTraversable(c, "allow_unknown") says. kStartBlocked / kGoalBlocked when that cell
// is outside the map or not traversable (the start is checked first); kNoPath when they are not
// connected; kDeadline when "deadline" passed (checked at the first and then every 4096
// expansions). start == goal is kFound with the one cell.
PlanResult PlanPath(const Costmap& costmap, Cell start, Cell goal, const PlanOptions& options);

// Path cost [m] (as PlanPath weighs it, Dijkstra over the same moves) from "source" to every
// cell; +infinity where unreachable. A blocked source gives a field of +infinity. When
// "options.deadline" passes the search stops: cells not yet settled stay +infinity and
// "complete" is false.
struct DistanceField {
  GridGeometry geometry;
  std::vector<float> cost;  // [m], row-major
  bool complete = true;     // false when the deadline cut the search short
  float At(Cell c) const { return cost[geometry.IndexOf(c)]; }
  // "c" is in the grid and has a finite cost.
  bool Reachable(Cell c) const;
};
DistanceField ComputeDistanceField(const Costmap& costmap, Cell source, const PlanOptions& options);

// ComputeDistanceField's search, run only as far as it is read. Cost() resumes the same
// Dijkstra, in the same order, until the cell asked for is settled, so every cost equals
// ComputeDistanceField(costmap, source, options).At(c) bit for bit, whatever was read before.
// Reachable() answers from a flood fill of the source's component (run once, at the first
// call, unless the search has settled everything by then), so it never runs the search; once
// the flood fill ran, Cost() of an unreachable cell returns at once, before it a cell that is
// unreachable drains the search, as ComputeDistanceField does. "options.deadline" is ignored
// (the search is never cut short). "costmap" must outlive the field and stay unchanged.
// Logically const but not thread-safe: reads extend the search, so one field is read by one
// thread at a time. Its buffers are recycled through a per-thread pool, so a field costs the
// cells its search touches, not fresh memory for the whole grid.
class LazyDistanceField {
 public:
  LazyDistanceField();  // no source: every cell unreachable
  LazyDistanceField(const Costmap& costmap, Cell source, const PlanOptions& options);
  LazyDistanceField(LazyDistanceField&&) noexcept;
  LazyDistanceField& operator=(LazyDistanceField&&) noexcept;
  ~LazyDistanceField();

  // False for a default-constructed field.
  bool has_source() const { return search_ != nullptr || complete_.has_value(); }
  // "c" is in the grid and has a finite cost. O(1) after the first call.
  bool Reachable(Cell c) const;
  // Path cost [m] from the source to "c" as ComputeDistanceField gives it; +infinity when
  // unreachable or outside the grid.
  float Cost(Cell c) const;
  // Settles every cell whose cost is below "bound" [m] (in the search's key order, to 1e-9 m).
  void GrowTo(double bound) const;
  // Settles every reachable cell (ComputeDistanceField's whole work, and no flood fill after),
  // then keeps only the costs, 4 bytes per cell, and returns the search's buffers to the pool.
  void Complete() const;
  // The cost of "c" when the search has already settled it, nullopt otherwise (never grows).
  std::optional<float> SettledCost(Cell c) const;
  // The search has settled every reachable cell.
  bool exhausted() const;

 private:
  struct Search;
  mutable std::unique_ptr<Search> search_;         // null once complete
  mutable std::optional<DistanceField> complete_;  // set by Complete()
};

}  // namespace vorex
