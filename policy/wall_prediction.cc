#include "policy/wall_prediction.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "core/grid_search.h"
#include "policy/joint_planner.h"

namespace vorex {

int64_t WithinSteps(GridSize size, const std::function<bool(int)>& is_seed, int steps,
                    const std::function<void(int)>& reached) {
  std::vector<int> step(static_cast<size_t>(size.width) * size.height, -1);
  std::vector<int> queue;
  for (int i = 0; i < static_cast<int>(step.size()); ++i) {
    if (is_seed(i)) {
      step[i] = 0;
      queue.push_back(i);
    }
  }
  int64_t count = 0;
  grid_search::FloodFill(
      size, queue,
      [&](int i, int j) {
        if (step[j] >= 0 || step[i] >= steps) return false;
        step[j] = step[i] + 1;
        reached(j);
        ++count;
        return true;
      },
      grid_search::kEightNeighbours);
  return count;
}

CoarseMap::CoarseMap(const OccupancyGrid& map, int band_cells, int margin_cells) {
  const GridGeometry& g = map.geometry();
  map_width_ = g.width();
  map_height_ = g.height();
  scale_ = g.resolution() >= kResolution * 0.99 ? 1.0 : g.resolution() / kResolution;
  const int full_w = static_cast<int>(std::ceil(map_width_ * scale_ - 1e-9));
  const int full_h = static_cast<int>(std::ceil(map_height_ * scale_ - 1e-9));
  if (full_w <= 0 || full_h <= 0) return;
  std::vector<uint8_t> full(static_cast<size_t>(full_w) * full_h, kUnknownState);
  int min_x = full_w, min_y = full_h, max_x = -1, max_y = -1;
  const std::vector<int8_t>& data = map.data();
  for (int y = 0; y < map_height_; ++y) {
    const int cy = std::min(full_h - 1, static_cast<int>(y * scale_ + 1e-9));
    const int8_t* row = data.data() + static_cast<size_t>(y) * map_width_;
    for (int x = 0; x < map_width_; ++x) {
      const int8_t v = row[x];
      if (v < 0) continue;
      const int cx = std::min(full_w - 1, static_cast<int>(x * scale_ + 1e-9));
      const uint8_t s = v >= OccupancyGrid::kObstacleThreshold ? kOccupiedState : kFreeState;
      uint8_t& cell = full[static_cast<size_t>(cy) * full_w + cx];
      cell = std::max(cell, s);
      min_x = std::min(min_x, cx);
      max_x = std::max(max_x, cx);
      min_y = std::min(min_y, cy);
      max_y = std::max(max_y, cy);
    }
  }
  if (max_x < 0) return;
  x0_ = std::max(0, min_x - margin_cells);
  y0_ = std::max(0, min_y - margin_cells);
  width_ = std::min(full_w, max_x + margin_cells + 1) - x0_;
  height_ = std::min(full_h, max_y + margin_cells + 1) - y0_;
  state_.resize(static_cast<size_t>(width_) * height_);
  for (int y = 0; y < height_; ++y) {
    std::copy_n(full.begin() + static_cast<ptrdiff_t>(y + y0_) * full_w + x0_, width_,
                state_.begin() + static_cast<ptrdiff_t>(y) * width_);
  }
  // The band: unknown cells within band_cells 8-connected steps of a known one.
  band_.assign(state_.size(), 0);
  band_count_ = WithinSteps(
      GridSize{width_, height_}, [&](int i) { return state_[i] != kUnknownState; }, band_cells,
      [&](int j) { band_[j] = 1; });
}

int64_t CoarseMap::CoarseIndexOf(int x, int y) const {
  if (x < 0 || y < 0 || x >= map_width_ || y >= map_height_) return -1;
  const int cx = static_cast<int>(x * scale_ + 1e-9) - x0_;
  const int cy = static_cast<int>(y * scale_ + 1e-9) - y0_;
  if (cx < 0 || cy < 0 || cx >= width_ || cy >= height_) return -1;
  return int64_t{cy} * width_ + cx;
}

std::vector<uint8_t> CoarseMap::Labels(const OccupancyGrid& truth) const {
  if (truth.geometry().width() != map_width_ || truth.geometry().height() != map_height_) {
    throw std::invalid_argument("CoarseMap::Labels: the truth's grid differs from the map's");
  }
  // Coarse cells past the map's last row or column (the ceil) hold no map cell: outside.
  std::vector<uint8_t> labels(state_.size(), 1);
  std::vector<uint8_t> seen(state_.size(), 0);
  const std::vector<int8_t>& data = truth.data();
  for (int y = 0; y < map_height_; ++y) {
    for (int x = 0; x < map_width_; ++x) {
      const int64_t c = CoarseIndexOf(x, y);
      if (c < 0) continue;
      const bool wall =
          data[static_cast<size_t>(y) * map_width_ + x] >= OccupancyGrid::kObstacleThreshold;
      if (!seen[c]) {
        seen[c] = 1;
        labels[c] = 0;
      }
      if (wall) labels[c] = 1;
    }
  }
  return labels;
}

OccupancyGrid PredictedWallsModel(const OccupancyGrid& map, const WallPredictor& predictor,
                                  double threshold) {
  OccupancyGrid model = OptimisticModel(map);
  const CoarseMap view(map, predictor.band_cells(), predictor.margin_cells());
  if (view.empty() || view.band_count() == 0) return model;
  const std::vector<float> p = predictor.OccupiedProbability(view);
  if (p.size() != view.state().size()) {
    throw std::logic_error("WallPredictor: a probability per coarse cell expected");
  }
  std::vector<int8_t>& out = model.mutable_data();
  const std::vector<int8_t>& in = map.data();
  const int w = map.geometry().width(), h = map.geometry().height();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (in[i] >= 0) continue;
      const int64_t c = view.CoarseIndexOf(x, y);
      if (c >= 0 && view.band()[c] && p[c] >= threshold) out[i] = kOccupied;
    }
  }
  return model;
}

namespace {
struct Shipped {
  std::mutex mutex;
  std::function<std::shared_ptr<const WallPredictor>()> loader;
  std::shared_ptr<const WallPredictor> predictor;
};
Shipped& TheShipped() {
  static Shipped shipped;
  return shipped;
}
}  // namespace

void SetWallPredictorLoader(std::function<std::shared_ptr<const WallPredictor>()> loader) {
  Shipped& s = TheShipped();
  const std::lock_guard lock(s.mutex);
  s.loader = std::move(loader);
  s.predictor.reset();
}

std::shared_ptr<const WallPredictor> ShippedWallPredictor() {
  Shipped& s = TheShipped();
  const std::lock_guard lock(s.mutex);
  if (s.predictor) return s.predictor;
  if (!s.loader) {
    throw std::runtime_error(
        "no wall predictor: the learned strategies are not registered in this program");
  }
  s.predictor = s.loader();
  return s.predictor;
}

}  // namespace vorex
