#pragma once
// Test helper: occupancy grids drawn as text, for the core/ unit tests.

#include <string>
#include <vector>

#include "core/occupancy_grid.h"

namespace vorex::testing {

// A map drawn as text, row 0 first: '.' free, '#' occupied, anything else unknown; origin
// (0, 0), "resolution" [m/cell].
inline OccupancyGrid DrawMap(const std::vector<std::string>& rows, double resolution) {
  const int height = static_cast<int>(rows.size());
  const int width = static_cast<int>(rows.front().size());
  OccupancyGrid map(GridGeometry(resolution, {0.0, 0.0}, {width, height}), kUnknown);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const char ch = rows[y][x];
      map.Set({x, y}, ch == '.' ? kFree : ch == '#' ? kOccupied : kUnknown);
    }
  }
  return map;
}

}  // namespace vorex::testing
