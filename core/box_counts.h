#pragma once
// Counts of set cells over axis-aligned boxes of a grid in O(1) per box: a summed-area table
// of a 0/1 mask (used by the ground-truth strategies and the joint planner to bound what a
// viewpoint can reveal).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/grid_geometry.h"

namespace vorex {

class BoxCounts {
 public:
  // "set": one entry per cell of "geometry", row-major, nonzero for a set cell.
  BoxCounts(const GridGeometry& geometry, const std::vector<uint8_t>& set)
      : width_(geometry.width()),
        height_(geometry.height()),
        sum_(static_cast<size_t>(width_ + 1) * (height_ + 1), 0) {
    for (int y = 0; y < height_; ++y) {
      int64_t row = 0;
      for (int x = 0; x < width_; ++x) {
        row += set[static_cast<size_t>(y) * width_ + x];
        sum_[At(x + 1, y + 1)] = sum_[At(x + 1, y)] + row;
      }
    }
  }
  // Set cells in [x0, x1) x [y0, y1), clipped to the grid.
  int64_t Count(CellBox box) const {
    const int x0 = std::clamp(box.x0, 0, width_), x1 = std::clamp(box.x1, 0, width_);
    const int y0 = std::clamp(box.y0, 0, height_), y1 = std::clamp(box.y1, 0, height_);
    if (x0 >= x1 || y0 >= y1) return 0;
    return sum_[At(x1, y1)] - sum_[At(x0, y1)] - sum_[At(x1, y0)] + sum_[At(x0, y0)];
  }
  // Set cells within "r" cells (a square) of (x, y), clipped to the grid.
  int64_t Around(int x, int y, int r) const {
    return Count(CellBox{x - r, y - r, x + r + 1, y + r + 1});
  }

 private:
  size_t At(int x, int y) const { return static_cast<size_t>(y) * (width_ + 1) + x; }
  int width_;
  int height_;
  std::vector<int64_t> sum_;
};

}  // namespace vorex
