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
  const double res = geometry.resolution();
  const Point2 o = geometry.origin();
  const int x_lo = std::max(0, static_cast<int>(std::floor((center.x - radius - o.x) / res)));
  const int y_lo = std::max(0, static_cast<int>(std::floor((center.y - radius - o.y) / res)));
  const int x_hi =
      std::min(geometry.width() - 1, static_cast<int>(std::floor((center.x + radius - o.x) / res)));
  const int y_hi = std::min(geometry.height() - 1,
                            static_cast<int>(std::floor((center.y + radius - o.y) / res)));
  const double r2 = radius * radius;
  int count = 0;
  for (int y = y_lo; y <= y_hi; ++y) {
    for (int x = x_lo; x <= x_hi; ++x) {
      const Cell c{x, y};
      const Point2 d = geometry.CenterOf(c) - center;
      if (Dot(d, d) <= r2 && map.IsUnknown(c)) ++count;
    }
  }
  return count * res * res;
}

}  // namespace vorex
