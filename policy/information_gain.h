#pragma once
// Estimates of how much unknown area a robot would see from a point, on the merged map.

#include "core/occupancy_grid.h"

namespace vorex {

// The unknown area [m^2] a range sensor at "from" [m] would see within "range" [m]: "rays"
// rays are sampled over the full circle at steps of one cell; each ray stops at an obstacle
// or the edge of the grid, and each unknown sample adds its annular-sector area
// (dtheta * r * dr). An optimistic estimate: unknown space is taken as see-through.
double VisibleUnknownArea(const OccupancyGrid& map, Point2 from, double range, int rays = 72);

// The area [m^2] of the unknown cells whose centres lie within "radius" [m] of "center" (as
// Umari and Mukhopadhyay's informationGain).
double UnknownAreaInDisc(const OccupancyGrid& map, Point2 center, double radius);

}  // namespace vorex
