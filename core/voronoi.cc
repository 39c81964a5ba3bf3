#include "core/voronoi.h"

// CGAL stays in this file: its headers are slow to compile.
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <queue>
#include <utility>

#include "core/grid_search.h"

namespace vorex {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using DataStructure = CGAL::Triangulation_data_structure_2<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, DataStructure>;

bool IsFinite(Point2 p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// Robots that take part in the triangulation: finite positions, one robot per distinct
// position (the lowest index among coincident robots).
std::vector<int> DistinctRobots(std::span<const Point2> robots) {
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(robots.size()); ++i) {
    if (IsFinite(robots[i])) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const Point2 p = robots[a];
    const Point2 q = robots[b];
    if (p.x != q.x) return p.x < q.x;
    if (p.y != q.y) return p.y < q.y;
    return a < b;
  });
  std::vector<int> distinct;
  for (size_t k = 0; k < order.size(); ++k) {
    if (k > 0 && robots[order[k]] == robots[order[k - 1]]) continue;
    distinct.push_back(order[k]);
  }
  return distinct;
}

// Delaunay neighbours N_i of every robot (indexed like "robots"; empty for robots not in
// "distinct"). Dimension 0 and 1 triangulations need no special case: their finite edges are
// exactly the segments between consecutive points on the line.
std::vector<std::vector<int>> DelaunayNeighbours(std::span<const Point2> robots,
                                                 const std::vector<int>& distinct) {
  std::vector<std::vector<int>> neighbours(robots.size());
  if (distinct.size() < 2) return neighbours;
  std::vector<std::pair<Kernel::Point_2, int>> points;
  points.reserve(distinct.size());
  for (const int i : distinct) points.emplace_back(Kernel::Point_2(robots[i].x, robots[i].y), i);
  Delaunay triangulation(points.begin(), points.end());
  assert(triangulation.number_of_vertices() == distinct.size());
  for (auto e = triangulation.finite_edges_begin(); e != triangulation.finite_edges_end(); ++e) {
    const Delaunay::Face_handle face = e->first;
    const int a = face->vertex(Delaunay::cw(e->second))->info();
    const int b = face->vertex(Delaunay::ccw(e->second))->info();
    neighbours[a].push_back(b);
    neighbours[b].push_back(a);
  }
  for (std::vector<int>& n : neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return neighbours;
}

// Sutherland-Hodgman against one half-plane: keeps the part of convex "polygon" closer to "p"
// than to "q" (the bisector counts as closer). The half-plane is evaluated as n . (v - m) with m
// the midpoint and n = q - p scaled to a largest component of 1, all halved before subtracting,
// so that no intermediate overflows for any finite coordinates.
std::vector<Point2> ClipByBisector(const std::vector<Point2>& polygon, Point2 p, Point2 q) {
  const Point2 mid = 0.5 * p + 0.5 * q;
  Point2 normal = 0.5 * q - 0.5 * p;
  normal = (1.0 / std::max(std::abs(normal.x), std::abs(normal.y))) * normal;
  auto side = [&](Point2 v) { return Dot(normal, v - mid); };
  std::vector<Point2> out;
  out.reserve(polygon.size() + 1);
  for (size_t k = 0; k < polygon.size(); ++k) {
    const Point2 a = polygon[k];
    const Point2 b = polygon[(k + 1) % polygon.size()];
    const double sa = side(a);
    const double sb = side(b);
    if (sa <= 0.0) out.push_back(a);
    if ((sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0)) {
      const double t = sa / (sa - sb);
      out.push_back(a + t * (b - a));
    }
  }
  return out;
}

// Drops consecutive vertices closer than "tolerance" [m]; a result with fewer than 3 vertices
// or no area becomes empty.
std::vector<Point2> Cleaned(std::vector<Point2> polygon, double tolerance) {
  std::vector<Point2> out;
  for (const Point2 p : polygon) {
    if (out.empty() || Distance(out.back(), p) > tolerance) out.push_back(p);
  }
  while (out.size() > 1 && Distance(out.back(), out.front()) <= tolerance) out.pop_back();
  if (out.size() < 3 || !(Polygon{out}.Area() > 0.0)) out.clear();
  return out;
}

// Distance from "p" to segment [a, b] [m].
double DistanceToSegment(Point2 p, Point2 a, Point2 b) {
  const Point2 ab = b - a;
  const double len2 = Dot(ab, ab);
  const double t = len2 > 0.0 ? std::clamp(Dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return Distance(p, a + t * ab);
}

constexpr double kSeedRadius = 0.5;  // [m]

// The cell a robot at "p" [m] starts its search from, if any (see GeodesicVoronoi).
std::optional<Cell> SeedCell(const Costmap& costmap, Point2 p, bool allow_unknown) {
  if (!IsFinite(p)) return std::nullopt;
  const GridGeometry& geometry = costmap.geometry();
  if (const std::optional<Cell> c = geometry.CellOf(p);
      c && costmap.IsTraversable(*c, allow_unknown)) {
    return c;
  }
  // Far from the grid no cell can qualify; checking first also keeps BoxAround's integer
  // conversion in range.
  const Point2 lo = geometry.origin();
  const Point2 hi = geometry.max_corner();
  const Point2 nearest{std::clamp(p.x, lo.x, hi.x), std::clamp(p.y, lo.y, hi.y)};
  if (Distance(nearest, p) > kSeedRadius) return std::nullopt;
  const CellBox box = geometry.BoxAround(p, kSeedRadius);
  std::optional<Cell> best;
  double best_distance = kSeedRadius;
  for (int y = box.y0; y < box.y1; ++y) {
    for (int x = box.x0; x < box.x1; ++x) {
      const Cell c{x, y};
      if (!costmap.IsTraversable(c, allow_unknown)) continue;
      const double d = Distance(geometry.CenterOf(c), p);
      if (d < best_distance || (!best && d <= best_distance)) {
        best = c;
        best_distance = d;
      }
    }
  }
  return best;
}

}  // namespace

bool WorldBox::empty() const {
  return !(IsFinite(min) && IsFinite(max) && min.x <= max.x && min.y <= max.y);
}

double WorldBox::Area() const { return empty() ? 0.0 : (max.x - min.x) * (max.y - min.y); }

WorldBox BoundsOf(const GridGeometry& geometry) {
  return {geometry.origin(), geometry.max_corner()};
}

bool Polygon::Contains(Point2 p) const {
  if (empty() || !IsFinite(p)) return false;
  bool inside = false;
  for (size_t k = 0, j = vertices.size() - 1; k < vertices.size(); j = k++) {
    const Point2 a = vertices[j];
    const Point2 b = vertices[k];
    if (DistanceToSegment(p, a, b) <= kBoundaryTolerance) return true;
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x_cross = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
      if (p.x < x_cross) inside = !inside;
    }
  }
  return inside;
}

double Polygon::Area() const {
  if (empty()) return 0.0;
  double twice = 0.0;
  for (size_t k = 0, j = vertices.size() - 1; k < vertices.size(); j = k++) {
    twice += vertices[j].x * vertices[k].y - vertices[k].x * vertices[j].y;
  }
  return 0.5 * std::abs(twice);
}

std::vector<VoronoiCell> EuclideanVoronoi(std::span<const Point2> robots, WorldBox bounds) {
  const std::vector<int> distinct = DistinctRobots(robots);
  std::vector<std::vector<int>> neighbours = DelaunayNeighbours(robots, distinct);
  std::vector<VoronoiCell> cells(robots.size());
  for (size_t i = 0; i < robots.size(); ++i) cells[i].robot = static_cast<int>(i);
  const double scale = std::max({1.0, std::abs(bounds.min.x), std::abs(bounds.min.y),
                                 std::abs(bounds.max.x), std::abs(bounds.max.y)});
  const double tolerance = 1e-12 * scale;  // [m]: vertices closer than this are one vertex
  for (const int i : distinct) {
    VoronoiCell& cell = cells[i];
    cell.neighbours = std::move(neighbours[i]);
    if (bounds.empty()) continue;
    std::vector<Point2> polygon = {
        bounds.min, {bounds.max.x, bounds.min.y}, bounds.max, {bounds.min.x, bounds.max.y}};
    const Point2 pi = robots[i];
    for (const int j : cell.neighbours) {
      polygon = ClipByBisector(polygon, pi, robots[j]);
      if (polygon.empty()) break;
    }
    cell.polygon.vertices = Cleaned(std::move(polygon), tolerance);
  }
  return cells;
}

int CellOwner(std::span<const VoronoiCell> cells, Point2 p) {
  for (const VoronoiCell& cell : cells) {
    if (cell.polygon.Contains(p)) return cell.robot;
  }
  return -1;
}

int GeodesicPartition::OwnerOf(Cell c) const {
  return geometry.Contains(c) ? owner[geometry.IndexOf(c)] : -1;
}

GeodesicPartition GeodesicVoronoi(const Costmap& costmap, std::span<const Point2> robots,
                                  const PlanOptions& options) {
  const GridGeometry& geometry = costmap.geometry();
  const int64_t n = geometry.cell_count();
  assert(n <= std::numeric_limits<int32_t>::max());
  GeodesicPartition partition;
  partition.geometry = geometry;
  partition.owner.assign(static_cast<size_t>(n), -1);
  partition.distance.assign(static_cast<size_t>(n), std::numeric_limits<float>::infinity());
  if (n == 0 || robots.empty()) return partition;

  const grid_search::MoveModel moves(costmap, options);
  const int width = geometry.width();

  // Labels (key, robot) compare lexicographically: cheaper first, then the lower robot index.
  // Keys are quantised path costs (grid_search::Key), so that sums equal in exact arithmetic tie
  // and the lower robot index wins regardless of rounding.
  struct Entry {
    int64_t key;
    int32_t robot;
    int32_t index;
    bool operator>(const Entry& o) const {
      if (key != o.key) return key > o.key;
      if (robot != o.robot) return robot > o.robot;
      return index > o.index;
    }
  };
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  std::vector<double> g(static_cast<size_t>(n), std::numeric_limits<double>::infinity());
  std::vector<int64_t> key(static_cast<size_t>(n), std::numeric_limits<int64_t>::max());
  std::vector<int32_t> label(static_cast<size_t>(n), std::numeric_limits<int32_t>::max());
  std::vector<uint8_t> closed(static_cast<size_t>(n), 0);
  auto better = [&](int64_t k, int32_t robot, int64_t i) {
    return k < key[i] || (k == key[i] && robot < label[i]);
  };

  for (size_t r = 0; r < robots.size(); ++r) {
    const std::optional<Cell> seed = SeedCell(costmap, robots[r], options.allow_unknown);
    if (!seed) continue;
    const int64_t i = geometry.IndexOf(*seed);
    const int32_t robot = static_cast<int32_t>(r);
    if (!better(0, robot, i)) continue;
    g[i] = 0.0;
    key[i] = 0;
    label[i] = robot;
    open.push({0, robot, static_cast<int32_t>(i)});
  }

  int64_t expansions = 0;
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    const int64_t i = e.index;
    if (closed[i]) continue;
    if (expansions++ % grid_search::kDeadlineCheckInterval == 0 && options.deadline.Expired()) {
      partition.complete = false;
      break;
    }
    // The first entry popped for a cell is its best label (every improvement pushes one).
    assert(e.key == key[i] && e.robot == label[i]);
    closed[i] = 1;
    partition.owner[i] = e.robot;
    partition.distance[i] = static_cast<float>(g[i]);
    const int x = static_cast<int>(i % width);
    const int y = static_cast<int>(i / width);
    moves.ForEachMove(x, y, i, [&](int64_t next, int, double step) {
      if (closed[next]) return;
      const double g_next = g[i] + step;
      const int64_t k_next = grid_search::Key(g_next);
      if (!better(k_next, e.robot, next)) return;
      g[next] = g_next;
      key[next] = k_next;
      label[next] = e.robot;
      open.push({k_next, e.robot, static_cast<int32_t>(next)});
    });
  }
  return partition;
}

}  // namespace vorex
