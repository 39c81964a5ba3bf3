#include "core/log_odds_map.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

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

// True when ValueOfLogOdds(log_odds) == kFree; the exponential only inside the band.
bool IsFreeLogOdds(float log_odds) {
  if (log_odds < kFreeLogOdds) return true;
  if (log_odds > kOccupiedLogOdds) return false;
  return ValueOfLogOdds(log_odds) == kFree;
}

// True when ValueOfLogOdds(a) != ValueOfLogOdds(b); the exponential only inside the band.
bool ValueDiffers(float a, float b) {
  if (a < kFreeLogOdds && b < kFreeLogOdds) return false;
  if (a > kOccupiedLogOdds && b > kOccupiedLogOdds) return false;
  return ValueOfLogOdds(a) != ValueOfLogOdds(b);
}

}  // namespace

LogOddsMap::LogOddsMap(GridGeometry geometry, LogOddsParams params)
    : geometry_(geometry),
      params_(params),
      log_odds_(static_cast<size_t>(geometry.cell_count()), 0.0f),
      observed_(static_cast<size_t>(geometry.cell_count()), 0) {}

LogOddsMap LogOddsMap::FromCells(GridGeometry geometry, LogOddsParams params,
                                 std::vector<float> log_odds, std::vector<uint8_t> observed) {
  const auto cells = static_cast<size_t>(geometry.cell_count());
  if (log_odds.size() != cells || observed.size() != cells) {
    throw std::invalid_argument("LogOddsMap::FromCells: " + std::to_string(log_odds.size()) +
                                " log-odds values and " + std::to_string(observed.size()) +
                                " observed flags for a grid of " + std::to_string(cells) +
                                " cells");
  }
  LogOddsMap map(geometry, params);
  for (size_t i = 0; i < cells; ++i) {
    if (!std::isfinite(log_odds[i]) || observed[i] > 1) {
      throw std::invalid_argument("LogOddsMap::FromCells: cell " + std::to_string(i) +
                                  " holds an invalid value");
    }
    if (observed[i] == 0) continue;
    ++map.known_count_;
    if (IsFreeLogOdds(log_odds[i])) ++map.free_count_;
  }
  map.log_odds_ = std::move(log_odds);
  map.observed_ = std::move(observed);
  return map;
}

namespace {

// The cells every beam of one scan passes through, in beam order: what Integrate applies.
// Tracing is the expensive part of an integration and depends only on the grid geometry, the
// sensor pose and the scan, so the last trace is kept per thread and reused when the same scan
// is integrated again into another map of the same geometry (a robot's own map and the merged
// map both integrate every scan). Keys compare bit for bit, so a reuse is exact.
struct ScanTrace {
  struct Beam {
    int32_t end;    // one past the beam's last cell in "cells"
    bool mark_end;  // the last cell is hit (else it is cleared like the others)
  };
  GridGeometry geometry;
  Pose2 pose;
  LaserScan scan;
  bool valid = false;
  std::vector<int32_t> cells;  // row-major indices
  std::vector<Beam> beams;     // only beams that touch the grid

  static ScanTrace& ForThisThread() {
    thread_local ScanTrace trace;
    return trace;
  }

  bool Matches(const GridGeometry& g, const Pose2& p, const LaserScan& s) const {
    const auto same = [](const auto& a, const auto& b) {
      return std::memcmp(&a, &b, sizeof(a)) == 0;
    };
    return valid && g == geometry && same(p.x, pose.x) && same(p.y, pose.y) &&
           same(p.yaw, pose.yaw) && same(s.angle_min, scan.angle_min) &&
           same(s.angle_increment, scan.angle_increment) && same(s.range_min, scan.range_min) &&
           same(s.range_max, scan.range_max) && s.ranges.size() == scan.ranges.size() &&
           std::memcmp(s.ranges.data(), scan.ranges.data(), s.ranges.size() * sizeof(float)) == 0;
  }

  // Traces "s" taken at "p" over grid "g" (see LogOddsMap::Integrate for the beam model).
  void Trace(const GridGeometry& g, const Pose2& p, const LaserScan& s) {
    valid = false;
    geometry = g;
    pose = p;
    scan = s;
    cells.clear();
    beams.clear();
    const Point2 origin = p.position();
    const double range_max = s.range_max;
    const bool can_clear_to_max = std::isfinite(range_max) && range_max > 0.0;
    const double surface_depth = g.LengthOf(0.01);  // [m]
    const int64_t width = g.width();
    for (size_t beam = 0; beam < s.ranges.size(); ++beam) {
      const double r = s.ranges[beam];
      if (std::isnan(r) || r < s.range_min) continue;
      const bool hit = r < range_max;
      if (!hit && !can_clear_to_max) continue;
      // A hit is a point on an obstacle's surface; a surface that lies on a cell boundary
      // belongs to the cell behind it, so the end point is pushed 1 % of a cell past it.
      const double length = hit ? r + surface_depth : range_max;
      const double angle = p.yaw + s.AngleOf(beam);
      const Point2 end{origin.x + length * std::cos(angle), origin.y + length * std::sin(angle)};
      // The hit goes to the cell containing the end point; when that lies outside the grid the
      // beam only clears. TraverseSegment ends exactly in CellOf(end) when it is inside.
      const bool mark_end = hit && g.CellOf(end).has_value();
      const size_t before = cells.size();
      TraverseSegment(g, origin, end, [&](Cell c) {
        cells.push_back(static_cast<int32_t>(c.y * width + c.x));
        return true;
      });
      if (cells.size() > before) beams.push_back({static_cast<int32_t>(cells.size()), mark_end});
    }
    valid = true;
  }
};

}  // namespace

void LogOddsMap::Integrate(const Pose2& sensor_pose, const LaserScan& scan) {
  if (geometry_.cell_count() == 0) return;
  assert(geometry_.cell_count() <= std::numeric_limits<int32_t>::max());
  ScanTrace& trace = ScanTrace::ForThisThread();
  if (!trace.Matches(geometry_, sensor_pose, scan)) trace.Trace(geometry_, sensor_pose, scan);

  float* const log_odds = log_odds_.data();
  uint8_t* const observed = observed_.data();
  const float lo = params_.clamp_min, hi = params_.clamp_max;
  // Adds "delta" to cell "index", clamped, records the cell the first time it is touched and
  // keeps the count of free cells (an unknown cell is not free).
  int64_t free_count = free_count_;
  // Returns whether the cell's ValueAt changed (a cell that becomes known always does).
  const auto update = [&](int32_t index, float delta) {
    float& l = log_odds[index];
    const float before = l;
    const bool was_free = observed[index] != 0 && IsFreeLogOdds(l);
    l = std::clamp(l + delta, lo, hi);
    free_count += static_cast<int64_t>(IsFreeLogOdds(l)) - static_cast<int64_t>(was_free);
    if (observed[index] == 0) {
      observed[index] = 1;
      ++known_count_;
      if (track_newly_known_) newly_known_.push_back(index);
      return true;
    }
    return ValueDiffers(before, l);
  };
  // Each beam clears the cells it passes; its last cell is hit or cleared. Cells are updated
  // beam by beam, in the order the beams were traced, as the clamp makes the order matter.
  // The cells of a beam lie on a segment, so the box of its first and last changed cells holds
  // every cell of it that changed.
  const int width = geometry_.width();
  const auto cell_box = [width](int32_t a, int32_t b) {
    const int ax = a % width, ay = a / width, bx = b % width, by = b / width;
    return CellBox{std::min(ax, bx), std::min(ay, by), std::max(ax, bx) + 1, std::max(ay, by) + 1};
  };
  const int32_t* const cells = trace.cells.data();
  int32_t begin = 0;
  CellBox changed = changed_box_;
  for (const ScanTrace::Beam& beam : trace.beams) {
    const int32_t last = beam.end - 1;
    int32_t first_changed = -1, last_changed = -1;
    for (int32_t k = begin; k < last; ++k) {
      if (update(cells[k], params_.miss)) {
        if (first_changed < 0) first_changed = k;
        last_changed = k;
      }
    }
    if (update(cells[last], beam.mark_end ? params_.hit : params_.miss)) {
      if (first_changed < 0) first_changed = last;
      last_changed = last;
    }
    if (first_changed >= 0) {
      changed = changed.Union(cell_box(cells[first_changed], cells[last_changed]));
    }
    begin = beam.end;
  }
  changed_box_ = changed;
  free_count_ = free_count;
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
