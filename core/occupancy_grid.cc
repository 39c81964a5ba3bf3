#include "core/occupancy_grid.h"

#include <algorithm>
#include <cassert>

namespace vorex {

OccupancyGrid::OccupancyGrid(GridGeometry geometry, int8_t fill)
    : geometry_(geometry), data_(static_cast<size_t>(geometry.cell_count()), fill) {}

OccupancyGrid::OccupancyGrid(GridGeometry geometry, std::vector<int8_t> data)
    : geometry_(geometry), data_(std::move(data)) {
  assert(static_cast<int64_t>(data_.size()) == geometry_.cell_count());
}

int64_t OccupancyGrid::CountKnown() const {
  return std::count_if(data_.begin(), data_.end(), [](int8_t v) { return v >= 0; });
}

}  // namespace vorex
