#pragma once
// An occupancy grid with nav_msgs/OccupancyGrid semantics: int8 values, -1 unknown, 0 free,
// 100 occupied (values in between are occupancy probabilities in percent), row-major, row 0 at
// the bottom.

#include <cstdint>
#include <vector>

#include "core/grid_geometry.h"

namespace vorex {

inline constexpr int8_t kUnknown = -1;
inline constexpr int8_t kFree = 0;
inline constexpr int8_t kOccupied = 100;

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  // A grid of "geometry" with every cell set to "fill".
  explicit OccupancyGrid(GridGeometry geometry, int8_t fill = kUnknown);
  // Takes "data" (row-major, geometry.cell_count() values).
  OccupancyGrid(GridGeometry geometry, std::vector<int8_t> data);

  const GridGeometry& geometry() const { return geometry_; }
  const std::vector<int8_t>& data() const { return data_; }
  std::vector<int8_t>& mutable_data() { return data_; }

  // The value of an in-grid cell.
  int8_t At(Cell c) const { return data_[geometry_.IndexOf(c)]; }
  void Set(Cell c, int8_t value) { data_[geometry_.IndexOf(c)] = value; }
  // The value at "c", or kUnknown for cells outside the grid.
  int8_t ValueOr(Cell c, int8_t outside = kUnknown) const {
    return geometry_.Contains(c) ? At(c) : outside;
  }

  // Classification used throughout vorex: a known cell with value >= "occupied_threshold" is an
  // obstacle, a known cell below it is free.
  static constexpr int8_t kObstacleThreshold = 65;
  bool IsUnknown(Cell c) const { return At(c) < 0; }
  bool IsObstacle(Cell c) const { return At(c) >= kObstacleThreshold; }
  bool IsFree(Cell c) const { return At(c) >= 0 && At(c) < kObstacleThreshold; }

  int64_t CountKnown() const;

 private:
  GridGeometry geometry_;
  std::vector<int8_t> data_;
};

}  // namespace vorex
