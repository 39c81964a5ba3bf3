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
};

// Plans from "start" to "goal". kStartBlocked / kGoalBlocked when that cell is outside the map
// or not traversable; kNoPath when they are not connected; kDeadline when "deadline" passed.
PlanResult PlanPath(const Costmap& costmap, Cell start, Cell goal, const PlanOptions& options);

// Path cost [m] (as PlanPath weighs it) from "source" to every cell; +infinity where
// unreachable. A blocked source gives a field of +infinity.
struct DistanceField {
  GridGeometry geometry;
  std::vector<float> cost;  // [m], row-major
  float At(Cell c) const { return cost[geometry.IndexOf(c)]; }
  bool Reachable(Cell c) const;
};
DistanceField ComputeDistanceField(const Costmap& costmap, Cell source, const PlanOptions& options);

}  // namespace vorex
