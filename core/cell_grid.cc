#include "core/cell_grid.h"

#include <algorithm>
#include <limits>

namespace vorex {

std::optional<OccupancyGrid> CellGridOf(std::span<const CellRun> runs,
                                        const GridGeometry& map_geometry) {
  // The runs clipped to the map, and their bounding box.
  const auto clipped = [&](const CellRun& r) {
    return CellRun{r.y, std::max(r.x_begin, 0), std::min(r.x_end, map_geometry.width())};
  };
  const auto kept = [&](const CellRun& c) {
    return c.y >= 0 && c.y < map_geometry.height() && c.x_begin < c.x_end;
  };
  CellBox box{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
              std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
  for (const CellRun& r : runs) {
    const CellRun c = clipped(r);
    if (!kept(c)) continue;
    box = {std::min(box.x0, c.x_begin), std::min(box.y0, c.y), std::max(box.x1, c.x_end),
           std::max(box.y1, c.y + 1)};
  }
  if (box.empty()) return std::nullopt;
  const GridGeometry geometry(map_geometry.resolution(),
                              map_geometry.CornerOf(Cell{box.x0, box.y0}),
                              GridSize{box.x1 - box.x0, box.y1 - box.y0});
  OccupancyGrid grid(geometry, kCellGridOutside);
  std::vector<int8_t>& data = grid.mutable_data();
  for (const CellRun& r : runs) {
    const CellRun c = clipped(r);
    if (!kept(c)) continue;
    const int64_t row = geometry.IndexOf(Cell{0, c.y - box.y0});
    std::fill(data.begin() + row + (c.x_begin - box.x0), data.begin() + row + (c.x_end - box.x0),
              kCellGridInside);
  }
  return grid;
}

}  // namespace vorex
