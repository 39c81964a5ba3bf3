#pragma once
// Exact grid traversal of a segment (Amanatides and Woo 1987): every cell the segment passes
// through, in order from its start.

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/grid_geometry.h"

namespace vorex {

// Calls "visit(Cell)" for each cell of "geometry" that the segment "from" -> "to" [m] crosses,
// in order, starting with the cell that contains "from". Stops early when "visit" returns
// false. The segment is clipped to the grid: cells outside it are never visited. Returns false
// when "visit" stopped the traversal, true otherwise.
template <typename Visit>
bool TraverseSegment(const GridGeometry& geometry, Point2 from, Point2 to, Visit&& visit) {
  const double res = geometry.resolution();
  const Point2 o = geometry.origin();
  // Work in cell units.
  double x0 = (from.x - o.x) / res, y0 = (from.y - o.y) / res;
  double x1 = (to.x - o.x) / res, y1 = (to.y - o.y) / res;
  const double w = geometry.width(), h = geometry.height();
  if (!(std::isfinite(x0) && std::isfinite(y0) && std::isfinite(x1) && std::isfinite(y1))) {
    return true;
  }
  // Liang-Barsky clip of the segment to [0, w] x [0, h].
  double t0 = 0.0, t1 = 1.0;
  const double dx = x1 - x0, dy = y1 - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0, w - x0, y0, h - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return true;
    } else {
      const double t = q[i] / p[i];
      if (p[i] < 0.0) {
        if (t > t1) return true;
        if (t > t0) t0 = t;
      } else {
        if (t < t0) return true;
        if (t < t1) t1 = t;
      }
    }
  }
  const double sx = x0 + t0 * dx, sy = y0 + t0 * dy;
  const double ex = x0 + t1 * dx, ey = y0 + t1 * dy;
  int cx = static_cast<int>(std::floor(sx)), cy = static_cast<int>(std::floor(sy));
  const int end_x = static_cast<int>(std::floor(ex)), end_y = static_cast<int>(std::floor(ey));
  // Clipping may land exactly on the far edge.
  auto clamp = [](int v, int hi) { return v < 0 ? 0 : (v >= hi ? hi - 1 : v); };
  cx = clamp(cx, geometry.width());
  cy = clamp(cy, geometry.height());
  const int last_x = clamp(end_x, geometry.width());
  const int last_y = clamp(end_y, geometry.height());

  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int step_x = dx > 0 ? 1 : (dx < 0 ? -1 : 0);
  const int step_y = dy > 0 ? 1 : (dy < 0 ? -1 : 0);
  // Parameter t (in units of the whole segment) at which the ray crosses the next cell border.
  double t_max_x = step_x == 0 ? kInf : ((step_x > 0 ? cx + 1 - x0 : cx - x0) / dx);
  double t_max_y = step_y == 0 ? kInf : ((step_y > 0 ? cy + 1 - y0 : cy - y0) / dy);
  const double t_delta_x = step_x == 0 ? kInf : std::abs(1.0 / dx);
  const double t_delta_y = step_y == 0 ? kInf : std::abs(1.0 / dy);

  // The number of cells is bounded by the Manhattan distance between the end cells.
  int remaining = std::abs(last_x - cx) + std::abs(last_y - cy);
  if (!visit(Cell{cx, cy})) return false;
  while (remaining-- > 0) {
    if (t_max_x < t_max_y) {
      cx += step_x;
      t_max_x += t_delta_x;
    } else {
      cy += step_y;
      t_max_y += t_delta_y;
    }
    if (cx < 0 || cy < 0 || cx >= geometry.width() || cy >= geometry.height()) return true;
    if (!visit(Cell{cx, cy})) return false;
  }
  return true;
}

// The distance [m] from "origin" along "angle" [rad] to the entry point of the first cell for
// which "is_blocked(Cell)" is true, or "max_range" [m] when none is met within it. A blocked
// cell that contains "origin" gives 0.
template <typename IsBlocked>
double CastRay(const GridGeometry& geometry, Point2 origin, double angle, double max_range,
               IsBlocked&& is_blocked) {
  const Point2 dir{std::cos(angle), std::sin(angle)};
  const Point2 end{origin.x + max_range * dir.x, origin.y + max_range * dir.y};
  double hit = max_range;
  const double res = geometry.resolution();
  const Point2 o = geometry.origin();
  TraverseSegment(geometry, origin, end, [&](Cell c) {
    if (!is_blocked(c)) return true;
    // Distance to where the ray enters cell c: the larger of the slab entry parameters.
    const double x_lo = o.x + c.x * res, y_lo = o.y + c.y * res;
    double t_enter = 0.0;
    if (dir.x != 0.0) {
      const double tx = ((dir.x > 0 ? x_lo : x_lo + res) - origin.x) / dir.x;
      t_enter = std::max(t_enter, tx);
    }
    if (dir.y != 0.0) {
      const double ty = ((dir.y > 0 ? y_lo : y_lo + res) - origin.y) / dir.y;
      t_enter = std::max(t_enter, ty);
    }
    hit = std::min(t_enter, max_range);
    return false;
  });
  return hit;
}

}  // namespace vorex
