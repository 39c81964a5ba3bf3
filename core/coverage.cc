#include "core/coverage.h"

#include <algorithm>
#include <cassert>

#include "core/grid_search.h"

namespace vorex {

double KnownShare(const LogOddsMap& map) {
  return static_cast<double>(map.CountKnown()) /
         static_cast<double>(std::max<int64_t>(1, map.geometry().cell_count()));
}

double KnownShare(const OccupancyGrid& map) {
  return static_cast<double>(map.CountKnown()) /
         static_cast<double>(std::max<int64_t>(1, map.geometry().cell_count()));
}

double ExploredFreeArea(const LogOddsMap& map) {
  const double resolution = map.geometry().resolution();
  return static_cast<double>(map.CountFree()) * resolution * resolution;
}

ExplorableArea::ExplorableArea(const OccupancyGrid& truth, std::span<const Point2> starts)
    : geometry_(truth.geometry()), mask_(static_cast<size_t>(geometry_.cell_count()), 0) {
  std::vector<int64_t> queue;
  for (Point2 p : starts) {
    const std::optional<Cell> c = geometry_.CellOf(p);
    if (!c || !truth.IsFree(*c) || mask_[geometry_.IndexOf(*c)]) continue;
    mask_[geometry_.IndexOf(*c)] = 1;
    queue.push_back(geometry_.IndexOf(*c));
  }
  grid_search::FloodFill(geometry_.size(), queue, [&](int64_t, int64_t i) {
    if (mask_[i] || !truth.IsFree(geometry_.CellAt(i))) return false;
    mask_[i] = 1;
    return true;
  });
  count_ = static_cast<int64_t>(queue.size());
}

double ExplorableArea::area_m2() const { return geometry_.AreaOf(count_); }

double ExplorableArea::CoverageOf(const OccupancyGrid& map) const {
  assert(map.geometry() == geometry_);
  if (count_ == 0) return 0.0;
  const std::vector<int8_t>& data = map.data();
  int64_t known = 0;
  for (size_t i = 0; i < mask_.size(); ++i) known += mask_[i] && data[i] >= 0;
  return static_cast<double>(known) / count_;
}

double ExplorableArea::OverlapOf(std::span<const OccupancyGrid* const> robot_maps) const {
  for (const OccupancyGrid* m : robot_maps) {
    assert(m != nullptr && m->geometry() == geometry_);
    (void)m;
  }
  int64_t explored = 0;
  int64_t overlapped = 0;
  for (size_t i = 0; i < mask_.size(); ++i) {
    if (!mask_[i]) continue;
    int seen = 0;
    for (const OccupancyGrid* m : robot_maps) {
      if (m->data()[i] >= 0 && ++seen == 2) break;
    }
    explored += seen >= 1;
    overlapped += seen >= 2;
  }
  return explored == 0 ? 0.0 : static_cast<double>(overlapped) / explored;
}

}  // namespace vorex
