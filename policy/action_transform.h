#pragma once
// The action transformation of the learned policies (paper, section 3.3): the actor's two
// outputs in (-1, 1) become a target point [m] in the map frame: a direction snapped to a
// feasible LiDAR beam, a distance, the Voronoi variants' clamp to the robot's own geodesic cell
// (path cost over the costmap, so walls bound it), and a reachability repair on the robot's
// costmap. Pure functions.

#include <array>
#include <optional>
#include <vector>

#include "core/costmap.h"
#include "core/laser_scan.h"
#include "core/pose.h"
#include "core/voronoi.h"

namespace vorex {

struct ActionConfig {
  // [m] The distance range a[1] maps to. 0.5 m is past the robot's own footprint and inflation
  // (a closer target teaches nothing); 4 m stays inside the 5 m LiDAR range, so the target lies
  // in the region the scan has just seen.
  double d_min = 0.5;
  double d_max = 4.0;
  // [m] Neighbouring beams whose ranges differ by more than this mark a range discontinuity
  // (an opening, a corner to look round): a feasible direction. Five cells of the 0.1 m maps,
  // well above the LiDAR's noise.
  double discontinuity = 0.5;
  // [m] The reachability search explores the traversable cells within this distance of the
  // robot (a square box). At least d_max plus a margin for paths that bend round obstacles.
  double reach_search_radius = 6.0;
};

// The actor's output decoded: a direction relative to the heading and a distance.
struct DecodedAction {
  double relative_direction = 0.0;  // [rad], a[0] * pi, in [-pi, pi]
  double distance = 0.0;            // [m], d_min + (a[1] + 1) / 2 * (d_max - d_min)
};

// Each a[i] is clamped to [-1, 1]; a NaN counts as 0.
DecodedAction DecodeAction(std::array<double, 2> action, const ActionConfig& config);

// Per beam: is it a feasible direction? A beam is feasible when it reads max range
// (LaserScan::IsMaxRange, so +infinity too) or when its range differs by more than
// "discontinuity" [m] from a neighbour's (either side; ranges capped at range_max first). A scan
// spanning the full circle wraps, its last beam neighbouring its first. NaN readings are never
// feasible and never form a discontinuity.
std::vector<bool> FeasibleBeams(const LaserScan& scan, const ActionConfig& config);

// The feasible beam whose direction in the map frame (yaw + scan.AngleOf(i); the sensor frame is
// taken as the robot's base frame) is nearest "direction" [rad, map frame], ties to the lower
// index; nullopt when no beam is feasible.
std::optional<int> NearestFeasibleBeam(const LaserScan& scan, const std::vector<bool>& feasible,
                                       double yaw, double direction);

// The Voronoi variants' constraint: the cell of robot "robot" (an index into the robots the
// partition was grown from) in a geodesic partition (GeodesicVoronoi over the costmap).
struct GeodesicCell {
  const GeodesicPartition* partition = nullptr;  // not owned; null constrains nothing
  int robot = -1;
};

// "to" [m] when "cell"'s robot owns the grid cell of "to"; otherwise the walk along the ray from
// "to" back to "from" (TraverseSegment) stops at the first grid cell the robot owns, or the one
// holding "from" (its own cell even when the partition seeded it elsewhere), and the result is
// the middle of the ray's chord through that grid cell: the farthest point of the ray in the
// robot's own geodesic cell. Returns "from" when the walk ends at "from"'s cell or "from" is
// outside the grid; "to" when "cell" has no partition.
Point2 ClampToGeodesicCell(const GeodesicCell& cell, Point2 from, Point2 to);

// The target repaired for reachability. A cell is usable when it is traversable through known
// space (Costmap::IsTraversable(c, false): known, neither lethal nor inscribed) and connected to
// the robot's cell by 4-connected usable cells inside the box of "reach_search_radius" around
// "from" (the robot's own cell seeds the search even when it is not traversable itself); without
// corner cutting, PlanPath's 8-connected moves reach exactly the same cells. Returns
// "to" when its cell is usable; else the walk from "to" back to "from" (TraverseSegment) stops at
// the first usable cell, and the result is the middle of the ray's chord through that cell (on
// the ray, inside the cell); with none, "from". "moved" tells whether the target changed.
struct ReachableTarget {
  Point2 target;       // [m]
  bool moved = false;  // not "to"
  bool found = true;   // false when no usable cell lies on the ray (target is "from")
};
ReachableTarget ReachableAlongRay(const Costmap& costmap, Point2 from, Point2 to,
                                  const ActionConfig& config);

struct ActionResult {
  Point2 target;                        // [m], map frame
  double direction = 0.0;               // [rad], map frame, after snapping
  double distance = 0.0;                // [m], the decoded distance before clamping and repair
  int beam = -1;                        // the snapped beam index, -1 when not snapped
  bool snapped = false;                 // the direction is that of "beam"
  bool clamped_to_cell = false;         // the target was moved back to the geodesic cell
  bool moved_for_reachability = false;  // the target was moved back to a reachable cell
  bool reachable = true;                // false when nothing on the ray was: target = position
};

// The whole transformation for a robot at "pose": decode "action"; direction = yaw +
// relative_direction, snapped to NearestFeasibleBeam of "scan" (kept raw when "scan" is null or
// has no feasible beam); target = position + distance * (cos, sin); with a non-null "cell" (the
// Voronoi variants) ClampToGeodesicCell; then ReachableAlongRay on "costmap".
ActionResult TransformAction(std::array<double, 2> action, const Pose2& pose, const LaserScan* scan,
                             const GeodesicCell* cell, const Costmap& costmap,
                             const ActionConfig& config);

}  // namespace vorex
