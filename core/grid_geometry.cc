#include "core/grid_geometry.h"

#include <cassert>
#include <cmath>

namespace vorex {

GridGeometry::GridGeometry(double resolution, Point2 origin, GridSize size)
    : resolution_(resolution), origin_(origin), size_(size) {
  assert(resolution > 0.0);
  assert(size.width >= 0 && size.height >= 0);
}

Cell GridGeometry::UnboundedCellOf(Point2 p) const {
  return {static_cast<int>(std::floor((p.x - origin_.x) / resolution_)),
          static_cast<int>(std::floor((p.y - origin_.y) / resolution_))};
}

CellBox GridGeometry::UnboundedBoxAround(Point2 p, double radius) const {
  const Cell lo = UnboundedCellOf({p.x - radius, p.y - radius});
  const Cell hi = UnboundedCellOf({p.x + radius, p.y + radius});
  return {lo.x, lo.y, hi.x + 1, hi.y + 1};
}

CellBox GridGeometry::BoxBetweenBorders(Point2 lo, Point2 hi) const {
  return {RoundCells(lo.x - origin_.x), RoundCells(lo.y - origin_.y), RoundCells(hi.x - origin_.x),
          RoundCells(hi.y - origin_.y)};
}

std::optional<Cell> GridGeometry::CellOf(Point2 p) const {
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return std::nullopt;
  const double fx = std::floor((p.x - origin_.x) / resolution_);
  const double fy = std::floor((p.y - origin_.y) / resolution_);
  if (fx < 0 || fy < 0 || fx >= size_.width || fy >= size_.height) return std::nullopt;
  return Cell{static_cast<int>(fx), static_cast<int>(fy)};
}

}  // namespace vorex
