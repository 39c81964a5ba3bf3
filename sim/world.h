#pragma once
// The simulator's ground truth: a binary occupancy grid of a building, its clearance field, and
// seeded start poses for a team of robots.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/occupancy_grid.h"
#include "core/pose.h"

namespace vorex {

// A disc footprint in the world frame: another robot, as seen by the LiDAR and the kinematics.
struct Disc {
  Point2 centre;        // [m]
  double radius = 0.0;  // [m]
};

// A ground-truth world. The truth holds only kFree (0) and kOccupied (100): every cell that a
// source map marks as an obstacle or as unknown becomes kOccupied, so unknown space is never
// traversable and is an opaque wall to the LiDAR. Everything outside the grid is an obstacle too.
class World {
 public:
  World() = default;
  // Builds the world "name" from "map": cells that OccupancyGrid::IsFree calls free become
  // kFree, all others (obstacles and unknown) kOccupied. Computes the clearance field.
  World(std::string name, const OccupancyGrid& map);

  // The spec the world was made from ("office", "random:7", "maps/depot.yaml").
  const std::string& name() const { return name_; }
  const OccupancyGrid& truth() const { return truth_; }
  const GridGeometry& geometry() const { return truth_.geometry(); }

  // True for an obstacle cell and for any cell outside the grid.
  bool IsObstacle(Cell c) const { return !geometry().Contains(c) || truth_.At(c) == kOccupied; }
  // Number of free cells, and their area [m^2].
  int64_t FreeCellCount() const { return free_cells_; }
  double FreeArea() const;

  // The distance [m] from "p" to the nearest obstacle cell (a cell is its full square; the
  // outside of the grid is an obstacle); 0 when "p" lies in an obstacle or outside the grid.
  // Exact below kExactClearance; above it, a lower bound within 2 cells of the exact value.
  static constexpr double kExactClearance = 0.6;  // [m]
  double ClearanceAt(Point2 p) const;
  // A cheap lower bound of ClearanceAt(p) [m], within 2 cells of it; 0 in obstacles and
  // outside the grid. No obstacle lies within this distance of "p".
  double ClearanceLowerBound(Point2 p) const;
  // True when no obstacle lies within "radius" [m] of "centre" (ClearanceAt(centre) >= radius).
  bool IsFreeDisc(Point2 centre, double radius) const;

  // "n" start poses for robots of "robot_radius" [m], deterministic in "seed": all in one
  // connected region that such a robot can drive through (the largest one), each with
  // clearance >= robot_radius + kStartMargin, pairwise >= kStartSpacing apart, each within
  // kTeamSpread of the first along a path through that region, headings uniform in [-pi, pi)
  // (a team that does not fit gets twice the spread, up to three times: 6, 12, 24 m; a team
  // that fits within kTeamSpread is drawn as if there were no such fallback).
  // Throws std::runtime_error when the world has no room for such a team, and
  // std::invalid_argument when "n" < 0.
  static constexpr double kStartMargin = 0.15;  // [m]
  static constexpr double kStartSpacing = 1.0;  // [m]
  static constexpr double kTeamSpread = 3.0;    // [m]
  // "team_spread" [m] in place of kTeamSpread: a team drawn within that path distance of its
  // first robot (issue 14's robots up to 10 m apart, in different rooms).
  std::vector<Pose2> SampleStarts(int n, double robot_radius, uint64_t seed,
                                  double team_spread = kTeamSpread) const;

 private:
  // Distance [m] from the centre of in-grid cell "index" to the nearest obstacle cell centre.
  float CentreDistance(int64_t index) const { return centre_distance_[index]; }
  // The exact clearance of "p" by a search of the obstacle cells within "search_radius" [m].
  double ExactClearance(Point2 p, double search_radius) const;

  std::string name_;
  OccupancyGrid truth_;
  double inverse_resolution_ = 1.0;  // [cells/m]
  int64_t free_cells_ = 0;
  std::vector<float> centre_distance_;  // [m], per cell, 0 for obstacle cells
};

// Built-in worlds, all at 0.1 m resolution with origin (0, 0), closed outer walls >= 0.2 m
// thick, one connected free region and doors >= 0.8 m wide:
//   "corridor"     World I of the paper: 20 m x 20 m of building hallways (1.2-2 m wide) with
//                  side rooms and dead ends.
//   "hall"         World II: a 40 m x 40 m hall with shelves, pillars, booths and a few
//                  partition walls.
//   "office"       World III: a 12 m x 17 m office floor of many rooms and doors.
//   "random:SEED"  a procedural building (rooms, corridors, doors, clutter) of 12-40 m per side;
//                  the same SEED (an unsigned integer) always gives the same world.
// Any spec ending in ".yaml" is loaded with LoadMap (core/map_io.h); a MapFileError passes
// through. Any other spec throws std::invalid_argument naming it and listing the valid ones.
World MakeWorld(std::string_view spec);

// The fixed built-in names: "corridor", "hall", "office".
std::vector<std::string> BuiltinWorldNames();

}  // namespace vorex
