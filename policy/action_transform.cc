#include "policy/action_transform.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>

#include "core/grid_search.h"
#include "core/raycast.h"

namespace vorex {
namespace {

double CleanAction(double a) { return std::isnan(a) ? 0.0 : std::clamp(a, -1.0, 1.0); }

// The middle of the chord of the segment "from" -> "to" [m] through grid cell "hit" (slab
// method), which the segment is known to cross; the cell's centre when rounding at a border
// would put it in a neighbour.
Point2 ChordMiddle(const GridGeometry& g, Point2 from, Point2 to, Cell hit) {
  const double res = g.resolution();
  const Point2 lo = g.CornerOf(hit);
  const Point2 ray = to - from;
  double t0 = 0.0, t1 = 1.0;
  const double origin[2] = {from.x, from.y}, dir[2] = {ray.x, ray.y}, low[2] = {lo.x, lo.y};
  for (int axis = 0; axis < 2; ++axis) {
    if (dir[axis] == 0.0) continue;
    double ta = (low[axis] - origin[axis]) / dir[axis];
    double tb = (low[axis] + res - origin[axis]) / dir[axis];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  const Point2 mid = from + (0.5 * (t0 + t1)) * ray;
  const std::optional<Cell> mid_cell = g.CellOf(mid);
  return mid_cell && *mid_cell == hit ? mid : g.CenterOf(hit);
}

}  // namespace

DecodedAction DecodeAction(std::array<double, 2> action, const ActionConfig& config) {
  const double a0 = CleanAction(action[0]), a1 = CleanAction(action[1]);
  return {a0 * std::numbers::pi, config.d_min + (a1 + 1.0) / 2.0 * (config.d_max - config.d_min)};
}

std::vector<bool> FeasibleBeams(const LaserScan& scan, const ActionConfig& config) {
  const size_t n = scan.ranges.size();
  std::vector<bool> feasible(n, false);
  if (n == 0) return feasible;
  const bool full_circle = std::abs(static_cast<double>(n) * scan.angle_increment) >=
                           2.0 * std::numbers::pi - std::abs(scan.angle_increment) / 2.0;
  auto capped = [&](size_t i) { return std::min<double>(scan.ranges[i], scan.range_max); };
  // REP-117: NaN is an invalid reading and -Inf "too close to measure"; neither says where the
  // free space ends, so neither makes a beam (or its neighbour) feasible.
  auto unusable = [&](size_t i) {
    const double r = scan.ranges[i];
    return std::isnan(r) || r == -std::numeric_limits<double>::infinity();
  };
  for (size_t i = 0; i < n; ++i) {
    if (unusable(i)) continue;
    if (scan.IsMaxRange(i)) feasible[i] = true;
  }
  const size_t pairs = full_circle ? n : n - 1;
  for (size_t i = 0; i < pairs && n > 1; ++i) {
    const size_t j = (i + 1) % n;
    if (unusable(i) || unusable(j)) continue;
    if (std::abs(capped(i) - capped(j)) > config.discontinuity) {
      feasible[i] = true;
      feasible[j] = true;
    }
  }
  return feasible;
}

std::optional<int> NearestFeasibleBeam(const LaserScan& scan, const std::vector<bool>& feasible,
                                       double yaw, double direction) {
  assert(feasible.size() == scan.ranges.size());
  std::optional<int> best;
  double best_gap = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < feasible.size(); ++i) {
    if (!feasible[i]) continue;
    const double gap = std::abs(NormalizeAngle(yaw + scan.AngleOf(i) - direction));
    if (gap < best_gap) {
      best_gap = gap;
      best = static_cast<int>(i);
    }
  }
  return best;
}

Point2 ClampToGeodesicCell(const GeodesicCell& cell, Point2 from, Point2 to) {
  if (cell.partition == nullptr) return to;
  const GeodesicPartition& partition = *cell.partition;
  const GridGeometry& g = partition.geometry;
  const std::optional<Cell> start = g.CellOf(from);
  if (!start) return from;
  if (const std::optional<Cell> goal = g.CellOf(to);
      goal && partition.OwnerOf(*goal) == cell.robot) {
    return to;
  }
  std::optional<Cell> hit;
  TraverseSegment(g, to, from, [&](Cell c) {
    if (c != *start && partition.OwnerOf(c) != cell.robot) return true;
    hit = c;
    return false;
  });
  if (!hit || *hit == *start) return from;
  return ChordMiddle(g, from, to, *hit);
}

ReachableTarget ReachableAlongRay(const Costmap& costmap, Point2 from, Point2 to,
                                  const ActionConfig& config) {
  const GridGeometry& g = costmap.geometry();
  const std::optional<Cell> start = g.CellOf(from);
  if (!start) return {from, !(from == to), false};

  // 4-connected flood over usable cells inside the search box.
  const CellBox box = g.BoxAround(from, config.reach_search_radius);
  const int bw = box.x1 - box.x0, bh = box.y1 - box.y0;
  std::vector<uint8_t> reached(static_cast<size_t>(std::max(0, bw) * std::max(0, bh)), 0);
  auto in_box = [&](Cell c) {
    return c.x >= box.x0 && c.x < box.x1 && c.y >= box.y0 && c.y < box.y1;
  };
  auto slot = [&](Cell c) { return static_cast<size_t>((c.y - box.y0) * bw + (c.x - box.x0)); };
  std::vector<size_t> queue;  // slots: box-local row-major indices
  if (in_box(*start)) {
    reached[slot(*start)] = 1;
    queue.push_back(slot(*start));
  }
  grid_search::FloodFill(GridSize{bw, bh}, queue, [&](size_t, size_t s) {
    const Cell m{box.x0 + static_cast<int>(s % bw), box.y0 + static_cast<int>(s / bw)};
    if (reached[s] || !costmap.IsTraversable(m, false)) return false;
    reached[s] = 1;
    return true;
  });
  auto usable = [&](Cell c) {
    return in_box(c) && reached[slot(c)] && (costmap.IsTraversable(c, false) || c == *start);
  };

  if (const std::optional<Cell> goal = g.CellOf(to); goal && usable(*goal))
    return {to, false, true};

  std::optional<Cell> hit;
  TraverseSegment(g, to, from, [&](Cell c) {
    if (!usable(c)) return true;
    hit = c;
    return false;
  });
  if (!hit) return {from, !(from == to), false};
  return {ChordMiddle(g, from, to, *hit), true, true};
}

ActionResult TransformAction(std::array<double, 2> action, const Pose2& pose, const LaserScan* scan,
                             const GeodesicCell* cell, const Costmap& costmap,
                             const ActionConfig& config) {
  const DecodedAction decoded = DecodeAction(action, config);
  ActionResult result;
  result.distance = decoded.distance;
  result.direction = NormalizeAngle(pose.yaw + decoded.relative_direction);
  if (scan != nullptr) {
    const std::optional<int> beam =
        NearestFeasibleBeam(*scan, FeasibleBeams(*scan, config), pose.yaw, result.direction);
    if (beam) {
      result.beam = *beam;
      result.snapped = true;
      result.direction = NormalizeAngle(pose.yaw + scan->AngleOf(static_cast<size_t>(*beam)));
    }
  }
  const Point2 position = pose.position();
  Point2 target =
      position + decoded.distance * Point2{std::cos(result.direction), std::sin(result.direction)};
  if (cell != nullptr) {
    const Point2 clamped = ClampToGeodesicCell(*cell, position, target);
    result.clamped_to_cell = !(clamped == target);
    target = clamped;
  }
  const ReachableTarget reachable = ReachableAlongRay(costmap, position, target, config);
  result.target = reachable.target;
  result.moved_for_reachability = reachable.moved;
  result.reachable = reachable.found;
  return result;
}

}  // namespace vorex
