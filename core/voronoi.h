#pragma once
// Voronoi partitions of the space between robots (paper, section 2.1, equation 1): the
// Euclidean one as polygons, and a geodesic one grown by path distance over a costmap.

#include <span>
#include <vector>

#include "core/astar.h"
#include "core/costmap.h"
#include "core/grid_geometry.h"
#include "core/pose.h"

namespace vorex {

// An axis-aligned rectangle in the world [m]: points p with min <= p <= max (both axes). Empty
// when max < min on either axis or a coordinate is not finite.
struct WorldBox {
  Point2 min;  // [m]
  Point2 max;  // [m]

  bool empty() const;
  double Area() const;  // [m^2], 0 when empty
};

// The world rectangle a grid covers [m].
WorldBox BoundsOf(const GridGeometry& geometry);

// A simple polygon, vertices counter-clockwise and closed implicitly (the last connects back to
// the first). Fewer than 3 vertices is the empty polygon.
struct Polygon {
  std::vector<Point2> vertices;  // [m]

  bool empty() const { return vertices.size() < 3; }
  // "p" [m] lies inside or on the boundary, within kBoundaryTolerance. False when empty or "p"
  // is not finite.
  bool Contains(Point2 p) const;
  // Enclosed area [m^2] (shoelace formula); 0 when empty.
  double Area() const;

  // Points this close to an edge [m] count as on the boundary.
  static constexpr double kBoundaryTolerance = 1e-9;
};

// The cell of one robot of a Euclidean Voronoi partition.
struct VoronoiCell {
  int robot = -1;   // index of the robot in the input
  Polygon polygon;  // [m], convex, inside the bounds; empty when the robot owns no area
  // The robot's Delaunay neighbours N_i (indices into the input, ascending): the robots whose
  // half-planes bound its (unclipped) Voronoi cell. Two neighbours' clipped cells may meet only
  // outside the bounds; then they share no edge in the returned polygons.
  std::vector<int> neighbours;
};

// Equation 1: V(i) = {q in Q : |q - p_i| <= |q - p_j| for every j in N_i}, with Q = "bounds" [m]
// and N_i the Delaunay neighbours of robot i (CGAL's Delaunay_triangulation_2 with exact
// predicates). Each cell is "bounds" clipped by the bisector half-plane towards each neighbour
// (Sutherland-Hodgman in doubles, overflow-free for any finite coordinates: vertices are
// accurate to rounding, about 1e-12 m on maps of hundreds of metres). Returns one cell per robot,
// in input order (cell k has robot k).
//
// Degenerate input never fails:
// - 0 robots: no cells. 1 robot: the whole bounds, no neighbours.
// - 2 robots, or collinear robots (a triangulation of dimension 0 or 1): neighbours are the
//   robots adjacent along the line; cells are strips between bisectors.
// - Coincident robots (exactly equal positions): the lowest index keeps the cell and the
//   neighbours; each other robot at that point gets an empty polygon and no neighbours, and is
//   nobody's neighbour.
// - A robot outside "bounds" keeps its Voronoi cell clipped to "bounds", which may be empty; the
//   cells still tile "bounds".
// - A robot with a non-finite coordinate is absent: empty polygon, no neighbours, nobody's
//   neighbour. Empty "bounds" gives every robot an empty polygon (neighbours still computed).
// A cell that clips to zero area is returned with an empty polygon.
std::vector<VoronoiCell> EuclideanVoronoi(std::span<const Point2> robots, WorldBox bounds);

// The robot of the first cell (in order) whose polygon contains "p" [m] (boundary included), or
// -1 when none does.
int CellOwner(std::span<const VoronoiCell> cells, Point2 p);

// A partition of a costmap's cells among robots by path cost: each traversable cell belongs to
// the robot that reaches it most cheaply.
struct GeodesicPartition {
  GridGeometry geometry;
  std::vector<int> owner;       // row-major; robot index, -1 where no robot reaches the cell
  std::vector<float> distance;  // [m], row-major; the owner's path cost, +infinity where -1
  bool complete = true;         // false when the deadline cut the search short

  // The owner of "c", -1 when "c" is unreachable or outside the grid.
  int OwnerOf(Cell c) const;
};

// Multi-source Dijkstra from every robot at once, with ComputeDistanceField's cost model
// (8-connected, no corner cutting, a step of length l [m] into a cell of cost c costs
// l * (1 + options.cost_weight * c), unknown cells as "options" say): afterwards distance[c] is
// the least path cost [m] from any robot to c, and owner[c] the robot achieving it; among robots
// at equal cost the lower index wins. Walls are respected: a cell behind a wall belongs to
// whoever gets round it first.
//
// A robot seeds its own cell at cost 0 when that cell is traversable; otherwise (outside the map
// or on a blocked cell) the traversable cell whose centre is nearest to it within 0.5 m (ties to
// the lower cell index), again at cost 0; with none, or a non-finite position, it owns nothing.
// When "options.deadline" passes (checked at the first and then every 4096 expansions) the
// search stops: cells not yet settled stay -1 and "complete" is false.
GeodesicPartition GeodesicVoronoi(const Costmap& costmap, std::span<const Point2> robots,
                                  const PlanOptions& options);

}  // namespace vorex
