#pragma once
// Grid path planning on a costmap: A* (8-connected, octile heuristic) and a Dijkstra distance
// field for "distance from here to everywhere".

#include <array>
#include <cstdint>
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

// Whether PlanPath(costmap, start, goal, options) finds a path (kFound, "options.deadline"
// ignored), without planning one: both cells in the grid and traversable, and in one
// 4-connected component of the traversable cells (which is what PlanPath's moves reach: a
// diagonal needs both orthogonal cells it passes). Two breadth-first fills, from "start" and from
// "goal", take turns one cell at a time until they meet or one has filled its whole component,
// so a reachable goal at distance d [cells] costs about d^2 cells touched, an unreachable one at
// most twice the smaller component. Thread-safe; each thread keeps one mark per grid cell of
// the largest grid it searched (reused without clearing).
bool Connected(const Costmap& costmap, Cell start, Cell goal, const PlanOptions& options);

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

// The 4-connected components of the cells a distance field may enter on "costmap" (Costmap::
// IsTraversable(c, "options.allow_unknown"); a diagonal move needs both orthogonal cells it
// passes, so 8-connected moves join no other component): the cells a field from a source in a
// component reaches. Labelled lazily, one component at a time, by Label(source), so that the
// fields of one round share one flood fill per component instead of one each. Label() writes,
// ComponentOf() reads: label every source first (one thread), then read from any thread.
// "costmap" must outlive it and stay unchanged.
class TraversableComponents {
 public:
  TraversableComponents(const Costmap& costmap, const PlanOptions& options);
  TraversableComponents(const TraversableComponents&) = delete;
  TraversableComponents& operator=(const TraversableComponents&) = delete;
  ~TraversableComponents();

  const GridGeometry& geometry() const { return geometry_; }
  // Forgets every label and takes "costmap" (of this geometry) instead of the one given
  // before: the same as a new TraversableComponents(costmap, options) with the same options,
  // without mapping fresh memory (a fresh label array costs a page fault per 4 kB it fills).
  void Reset(const Costmap& costmap);
  // Labels the component of in-grid cell "source" (a no-op when labelled already) and returns
  // its label (>= 1); 0 when "source" may not be entered.
  uint32_t Label(Cell source);
  // The label of in-grid cell "c": that of its component when Label() was called for a cell
  // of it, else 0.
  uint32_t ComponentOf(Cell c) const { return labels_[geometry_.IndexOf(c)]; }

 private:
  GridGeometry geometry_;
  std::array<float, 256> weight_{};
  const uint8_t* cost_ = nullptr;
  uint32_t* labels_ = nullptr;  // per cell, zeroed pages: memory as the fills touch it
  uint32_t next_label_ = 1;
  std::vector<int32_t> queue_;
  std::vector<int32_t> labelled_;  // every cell labelled since the last Reset
};

// ComputeDistanceField's search, run only as far as it is read. Cost() resumes the same
// Dijkstra, in the same order, until the cell asked for is settled, so every cost equals
// ComputeDistanceField(costmap, source, options).At(c) bit for bit, whatever was read before.
// Reachable() answers from a flood fill of the source's component (run once, at the first
// call, unless the search has settled everything by then), so it never runs the search; once
// the flood fill ran, Cost() of an unreachable cell returns at once, before it a cell that is
// unreachable drains the search, as ComputeDistanceField does. "options.deadline" is ignored
// (the search is never cut short). "costmap" must outlive the field and stay unchanged.
// Logically const but not thread-safe: reads extend the search, so one field is read by one
// thread at a time (different fields may be built, grown and read on different threads at
// once). Its buffers are recycled through a process-wide pool (up to kPooledBytes), and fresh
// buffers are zeroed pages the system maps as the search first touches them, so a field costs
// the cells its search touches, not fresh memory for the whole grid.
class LazyDistanceField {
 public:
  // [bytes] of search buffers (and, apart, of completed fields' cost arrays) the pool keeps
  // for the next fields: 20 bytes per cell of a search, 4 of a cost array.
  static constexpr size_t kPooledBytes = size_t{64} << 20;

  LazyDistanceField();  // no source: every cell unreachable
  LazyDistanceField(const Costmap& costmap, Cell source, const PlanOptions& options);
  // The same field, answering Reachable() from "components" (labelled for "source" already,
  // made for the same costmap and options, and outliving the field) instead of a flood fill of
  // its own: the costs and every answer are the same as without.
  LazyDistanceField(const Costmap& costmap, Cell source, const PlanOptions& options,
                    const TraversableComponents* components);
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
