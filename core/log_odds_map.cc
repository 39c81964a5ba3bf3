#include "core/log_odds_map.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <optional>

#include "core/raycast.h"

namespace vorex {
namespace {

// Occupancy probabilities that separate free, in-between and occupied cells (see ValueAt).
constexpr double kFreeBelow = 0.35;
constexpr double kOccupiedAbove = 0.65;

// Log-odds safely outside the in-between band: below kFreeLogOdds a cell is certainly free,
// above kOccupiedLogOdds certainly occupied, so the exponential is only needed in between.
// (logit(0.35) = -0.619, logit(0.65) = 0.619; the margin absorbs rounding.)
const float kFreeLogOdds = static_cast<float>(std::log(kFreeBelow / (1.0 - kFreeBelow)) - 1e-3);
const float kOccupiedLogOdds =
    static_cast<float>(std::log(kOccupiedAbove / (1.0 - kOccupiedAbove)) + 1e-3);

int8_t ValueOfLogOdds(float log_odds) {
  if (log_odds < kFreeLogOdds) return kFree;
  if (log_odds > kOccupiedLogOdds) return kOccupied;
  const double p = 1.0 - 1.0 / (1.0 + std::exp(static_cast<double>(log_odds)));
  if (p < kFreeBelow) return kFree;
  if (p > kOccupiedAbove) return kOccupied;
  return static_cast<int8_t>(std::lround(100.0 * p));
}

}  // namespace

LogOddsMap::LogOddsMap(GridGeometry geometry, LogOddsParams params)
    : geometry_(geometry),
      params_(params),
      log_odds_(static_cast<size_t>(geometry.cell_count()), 0.0f),
      observed_(static_cast<size_t>(geometry.cell_count()), 0) {}

void LogOddsMap::Integrate(const Pose2& sensor_pose, const LaserScan& scan) {
  if (geometry_.cell_count() == 0) return;
  const Point2 origin = sensor_pose.position();
  const double range_max = scan.range_max;
  const bool can_clear_to_max = std::isfinite(range_max) && range_max > 0.0;
  const double surface_depth = 0.01 * geometry_.resolution();  // [m]

  // Adds "delta" to cell "index", clamped, and records the cell the first time it is touched.
  const auto update = [this](int64_t index, float delta) {
    float& l = log_odds_[static_cast<size_t>(index)];
    l = std::clamp(l + delta, params_.clamp_min, params_.clamp_max);
    uint8_t& seen = observed_[static_cast<size_t>(index)];
    if (seen == 0) {
      seen = 1;
      ++known_count_;
      if (track_newly_known_) newly_known_.push_back(index);
    }
  };

  for (size_t beam = 0; beam < scan.ranges.size(); ++beam) {
    const double r = scan.ranges[beam];
    if (std::isnan(r) || r < scan.range_min) continue;
    const bool hit = r < range_max;
    if (!hit && !can_clear_to_max) continue;
    // A hit is a point on an obstacle's surface; a surface that lies on a cell boundary
    // belongs to the cell behind it, so the end point is pushed 1 % of a cell past it.
    const double length = hit ? r + surface_depth : range_max;
    const double angle = sensor_pose.yaw + scan.AngleOf(beam);
    const Point2 end{origin.x + length * std::cos(angle), origin.y + length * std::sin(angle)};
    // The hit goes to the cell containing the end point; when that lies outside the grid the
    // beam only clears. TraverseSegment ends exactly in CellOf(end) when it is inside.
    const bool mark_end = hit && geometry_.CellOf(end).has_value();

    // Each cell is cleared once the walk has moved past it; the last one is decided after.
    int64_t previous = -1;
    TraverseSegment(geometry_, origin, end, [&](Cell c) {
      if (previous >= 0) update(previous, params_.miss);
      previous = geometry_.IndexOf(c);
      return true;
    });
    if (previous >= 0) update(previous, mark_end ? params_.hit : params_.miss);
  }
}

int8_t LogOddsMap::ValueAt(Cell c) const {
  const int64_t index = geometry_.IndexOf(c);
  if (observed_[static_cast<size_t>(index)] == 0) return kUnknown;
  return ValueOfLogOdds(log_odds_[static_cast<size_t>(index)]);
}

OccupancyGrid LogOddsMap::ToOccupancyGrid() const {
  std::vector<int8_t> data(log_odds_.size(), kUnknown);
  for (size_t i = 0; i < data.size(); ++i) {
    if (observed_[i] != 0) data[i] = ValueOfLogOdds(log_odds_[i]);
  }
  return OccupancyGrid(geometry_, std::move(data));
}

void LogOddsMap::RefreshOccupancyGrid(OccupancyGrid& grid, CellBox box) const {
  assert(grid.geometry() == geometry_);
  box = geometry_.Clip(box);
  std::vector<int8_t>& data = grid.mutable_data();
  for (int y = box.y0; y < box.y1; ++y) {
    for (int x = box.x0; x < box.x1; ++x) {
      const size_t i = static_cast<size_t>(geometry_.IndexOf({x, y}));
      data[i] = observed_[i] != 0 ? ValueOfLogOdds(log_odds_[i]) : kUnknown;
    }
  }
}

}  // namespace vorex
