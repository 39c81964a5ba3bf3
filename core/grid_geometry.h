#pragma once
// The one value type that owns world <-> cell arithmetic. Nothing else converts between metres
// and cell indices.

#include <cmath>
#include <cstdint>
#include <optional>

#include "core/pose.h"

namespace vorex {

// A cell index: column `x` and row `y`, row 0 at the bottom (nav_msgs/OccupancyGrid order).
struct Cell {
  int x = 0;
  int y = 0;

  friend bool operator==(const Cell&, const Cell&) = default;
};

// The size of a grid in cells.
struct GridSize {
  int width = 0;   // [cells], along x
  int height = 0;  // [cells], along y

  friend bool operator==(const GridSize&, const GridSize&) = default;
};

// A rectangle of cells: columns [x0, x1) and rows [y0, y1). Empty when x0 >= x1 or y0 >= y1.
struct CellBox {
  int x0 = 0;
  int y0 = 0;
  int x1 = 0;
  int y1 = 0;

  bool empty() const { return x0 >= x1 || y0 >= y1; }
  // The smallest box holding both (an empty box adds nothing).
  CellBox Union(const CellBox& o) const {
    if (empty()) return o;
    if (o.empty()) return *this;
    return {x0 < o.x0 ? x0 : o.x0, y0 < o.y0 ? y0 : o.y0, x1 > o.x1 ? x1 : o.x1,
            y1 > o.y1 ? y1 : o.y1};
  }
  CellBox Grown(int cells) const { return {x0 - cells, y0 - cells, x1 + cells, y1 + cells}; }
  friend bool operator==(const CellBox&, const CellBox&) = default;
};

// A position in cell units [cells], continuous: (0, 0) is the origin corner and (i + 0.5,
// j + 0.5) the centre of cell (i, j). Not a cell index and not a world point.
struct GridPoint {
  double x = 0.0;  // [cells]
  double y = 0.0;  // [cells]
};

// Resolution, origin and size of a row-major grid. The origin is the world position of the
// outer corner of cell (0, 0), as in a ROS map YAML (the map's yaw is not modelled: it is 0).
class GridGeometry {
 public:
  GridGeometry() = default;
  // "resolution" [m/cell] > 0; "origin" [m]; "size" [cells] >= 0 in both dimensions.
  GridGeometry(double resolution, Point2 origin, GridSize size);

  double resolution() const { return resolution_; }  // [m/cell]
  Point2 origin() const { return origin_; }          // [m]
  GridSize size() const { return size_; }
  int width() const { return size_.width; }
  int height() const { return size_.height; }
  int64_t cell_count() const { return int64_t{size_.width} * size_.height; }
  double width_m() const { return size_.width * resolution_; }    // [m]
  double height_m() const { return size_.height * resolution_; }  // [m]
  // The world position of the corner opposite the origin [m].
  Point2 max_corner() const { return {origin_.x + width_m(), origin_.y + height_m()}; }

  bool Contains(Cell c) const {
    return c.x >= 0 && c.y >= 0 && c.x < size_.width && c.y < size_.height;
  }
  // The cell containing "p" [m], or nullopt when "p" lies outside the grid. A point on a
  // boundary between cells belongs to the cell above/right of it.
  std::optional<Cell> CellOf(Point2 p) const;
  // The cell containing "p" even when it is outside the grid (indices may be out of range).
  Cell UnboundedCellOf(Point2 p) const;
  // The world position of the centre of "c" [m]; defined for any cell, inside or not.
  Point2 CenterOf(Cell c) const { return CenterAt(c.x, c.y); }
  // CenterOf for a fractional cell index ("x", "y") [cells], e.g. the mean index of a cluster of
  // cells: origin + (index + 0.5) * resolution [m].
  Point2 CenterAt(double x, double y) const {
    return {origin_.x + (x + 0.5) * resolution_, origin_.y + (y + 0.5) * resolution_};
  }
  // The world position of the corner of "c" nearest the origin [m]: the cell covers
  // [CornerOf(c), CornerOf(c) + resolution] on both axes. Defined for any cell.
  Point2 CornerOf(Cell c) const {
    return {origin_.x + c.x * resolution_, origin_.y + c.y * resolution_};
  }
  // "p" [m] in cell units from the origin corner, (p - origin) / resolution [cells]; any "p".
  GridPoint GridPointOf(Point2 p) const {
    return {(p.x - origin_.x) / resolution_, (p.y - origin_.y) / resolution_};
  }

  // A length [m] as a whole number of cells: FloorCells gives the whole cells that fit in it,
  // CeilCells the fewest that span it (e.g. a search radius), RoundCells the nearest count
  // (std::lround: halves away from zero). The count must fit in an int.
  int FloorCells(double length) const { return static_cast<int>(std::floor(length / resolution_)); }
  int CeilCells(double length) const { return static_cast<int>(std::ceil(length / resolution_)); }
  int RoundCells(double length) const {
    return static_cast<int>(std::lround(length / resolution_));
  }
  // The length of "cells" cells [m] (any real number of cells).
  double LengthOf(double cells) const { return cells * resolution_; }
  // The area of "cells" cells [m^2].
  double AreaOf(int64_t cells) const { return cells * resolution_ * resolution_; }

  // Row-major index of an in-grid cell.
  int64_t IndexOf(Cell c) const { return int64_t{c.y} * size_.width + c.x; }
  Cell CellAt(int64_t index) const {
    return {static_cast<int>(index % size_.width), static_cast<int>(index / size_.width)};
  }

  // "box" clipped to the grid.
  CellBox Clip(const CellBox& box) const {
    auto clamp = [](int v, int hi) { return v < 0 ? 0 : (v > hi ? hi : v); };
    return {clamp(box.x0, size_.width), clamp(box.y0, size_.height), clamp(box.x1, size_.width),
            clamp(box.y1, size_.height)};
  }
  // The cells that hold a point within "radius" [m] of "p" along both axes (the square box
  // of the disc), clipped to the grid.
  CellBox BoxAround(Point2 p, double radius) const { return Clip(UnboundedBoxAround(p, radius)); }
  // The same box, not clipped (indices may be out of range).
  CellBox UnboundedBoxAround(Point2 p, double radius) const;
  // The cells between the cell borders nearest to "lo" and "hi" [m] (a rectangle in metres
  // snapped to the grid lines, each border rounded as RoundCells), not clipped. Empty when two
  // opposite borders round to the same grid line.
  CellBox BoxBetweenBorders(Point2 lo, Point2 hi) const;

  friend bool operator==(const GridGeometry&, const GridGeometry&) = default;

 private:
  double resolution_ = 1.0;
  Point2 origin_;
  GridSize size_;
};

}  // namespace vorex
