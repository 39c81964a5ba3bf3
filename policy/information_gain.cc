#include "policy/information_gain.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace vorex {

double VisibleUnknownArea(const OccupancyGrid& map, Point2 from, double range, int rays) {
  if (rays <= 0 || range <= 0.0) return 0.0;
  const GridGeometry& geometry = map.geometry();
  const double dr = geometry.resolution();
  const double dtheta = 2.0 * std::numbers::pi / rays;
  double area = 0.0;
  for (int k = 0; k < rays; ++k) {
    const double angle = k * dtheta;
    const Point2 dir{std::cos(angle), std::sin(angle)};
    for (double r = 0.5 * dr; r < range; r += dr) {
      const auto cell = geometry.CellOf(from + r * dir);
      if (!cell || map.IsObstacle(*cell)) break;
      if (map.IsUnknown(*cell)) area += dtheta * r * dr;
    }
  }
  return area;
}

double UnknownAreaInDisc(const OccupancyGrid& map, Point2 center, double radius) {
  const GridGeometry& geometry = map.geometry();
  const CellBox box = geometry.BoxAround(center, radius);
  const double r2 = radius * radius;
  int count = 0;
  for (int y = box.y0; y < box.y1; ++y) {
    for (int x = box.x0; x < box.x1; ++x) {
      const Cell c{x, y};
      const Point2 d = geometry.CenterOf(c) - center;
      if (Dot(d, d) <= r2 && map.IsUnknown(c)) ++count;
    }
  }
  return geometry.AreaOf(count);
}

}  // namespace vorex
