#pragma once
// Grid path planning on a costmap: A* (8-connected, octile heuristic) and a Dijkstra distance
// field for "distance from here to everywhere".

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

}  // namespace vorex
