#include "core/astar.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <queue>

namespace vorex {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// The deadline is read once per this many expansions (a power of two).
constexpr int64_t kDeadlineCheckInterval = 4096;

// The 8 moves, orthogonal first; the order fixes how equal-cost paths are broken.
struct Move {
  int dx;
  int dy;
};
constexpr Move kMoves[8] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}, {1, 1}, {-1, 1}, {-1, -1}, {1, -1}};

// The costmap as per-cell step weights on a grid padded by one blocked cell on every side, so
// that moves need no bounds checks. Padded index p = (y + 1) * stride + (x + 1).
class SearchGrid {
 public:
  SearchGrid(const Costmap& costmap, const PlanOptions& options)
      : width_(costmap.geometry().width()),
        height_(costmap.geometry().height()),
        stride_(width_ + 2),
        resolution_(costmap.geometry().resolution()),
        weight_(static_cast<size_t>(stride_) * (height_ + 2), -1.0f) {
    assert(options.cost_weight >= 0.0);
    const double unknown_cost = std::clamp(options.unknown_cost, 0, 252);
    const std::vector<uint8_t>& cost = costmap.data();
    for (int y = 0; y < height_; ++y) {
      const uint8_t* row = cost.data() + static_cast<size_t>(y) * width_;
      float* out = weight_.data() + Padded(0, y);
      for (int x = 0; x < width_; ++x) {
        const uint8_t c = row[x];
        if (c < Costmap::kInscribed) {
          out[x] = static_cast<float>(1.0 + options.cost_weight * c);
        } else if (c == Costmap::kNoInformation && options.allow_unknown) {
          out[x] = static_cast<float>(1.0 + options.cost_weight * unknown_cost);
        }
      }
    }
    for (int k = 0; k < 8; ++k) {
      offset_[k] = kMoves[k].dy * stride_ + kMoves[k].dx;
      const bool diagonal = kMoves[k].dx != 0 && kMoves[k].dy != 0;
      length_[k] = diagonal ? resolution_ * std::numbers::sqrt2 : resolution_;
    }
  }

  int64_t padded_size() const { return static_cast<int64_t>(weight_.size()); }
  int64_t Padded(int x, int y) const { return int64_t{y + 1} * stride_ + (x + 1); }
  Cell CellOfPadded(int64_t p) const {
    return {static_cast<int>(p % stride_) - 1, static_cast<int>(p / stride_) - 1};
  }
  double resolution() const { return resolution_; }

  // Calls "relax(next, step_cost [m])" for every move out of padded cell "p" into an enterable
  // cell; a diagonal move only when both orthogonal cells it passes are enterable.
  template <typename Relax>
  void ForEachMove(int64_t p, Relax&& relax) const {
    const float* w = weight_.data();
    for (int k = 0; k < 4; ++k) {
      const int64_t next = p + offset_[k];
      if (w[next] >= 0.0f) relax(next, k, length_[k] * w[next]);
    }
    for (int k = 4; k < 8; ++k) {
      const int64_t next = p + offset_[k];
      if (w[next] < 0.0f) continue;
      if (w[p + kMoves[k].dx] < 0.0f || w[p + int64_t{kMoves[k].dy} * stride_] < 0.0f) continue;
      relax(next, k, length_[k] * w[next]);
    }
  }

 private:
  int width_;
  int height_;
  int stride_;
  double resolution_;
  std::vector<float> weight_;
  int64_t offset_[8];
  double length_[8];
};

// Octile distance between two cells [cells]: the shortest 8-connected path on an empty grid.
double Octile(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  return std::max(dx, dy) + (std::numbers::sqrt2 - 1.0) * std::min(dx, dy);
}

// An open-list entry; "key" is f for A* and g for Dijkstra, quantised to kKeyQuantum so that
// sums equal in exact arithmetic compare equal despite rounding; ties go to the smaller "tie"
// (the heuristic part: the entry nearer the goal), then the smaller cell index, so the order
// never depends on the heap. Without the quantisation, rounding noise decides between the
// many equal-f cells of an open grid and A* expands all of them.
constexpr double kKeyQuantum = 1e-9;  // [m]
int64_t Key(double cost) { return std::llround(cost / kKeyQuantum); }
struct OpenEntry {
  int64_t key;
  float tie;
  int32_t index;  // padded cell index
};
struct ExpandsLater {
  bool operator()(const OpenEntry& a, const OpenEntry& b) const {
    if (a.key != b.key) return a.key > b.key;
    if (a.tie != b.tie) return a.tie > b.tie;
    return a.index > b.index;
  }
};
using OpenList = std::priority_queue<OpenEntry, std::vector<OpenEntry>, ExpandsLater>;

OpenList MakeOpenList(int64_t reserve) {
  std::vector<OpenEntry> storage;
  storage.reserve(static_cast<size_t>(reserve));
  return OpenList(ExpandsLater(), std::move(storage));
}

double CellPathLength(const std::vector<Cell>& cells, double resolution) {
  double length = 0.0;
  for (size_t i = 1; i < cells.size(); ++i) {
    const bool diagonal = cells[i].x != cells[i - 1].x && cells[i].y != cells[i - 1].y;
    length += diagonal ? resolution * std::numbers::sqrt2 : resolution;
  }
  return length;
}

}  // namespace

PlanResult PlanPath(const Costmap& costmap, Cell start, Cell goal, const PlanOptions& options) {
  PlanResult result;
  if (!costmap.IsTraversable(start, options.allow_unknown)) {
    result.status = PlanStatus::kStartBlocked;
    return result;
  }
  if (!costmap.IsTraversable(goal, options.allow_unknown)) {
    result.status = PlanStatus::kGoalBlocked;
    return result;
  }
  if (start == goal) {
    result.status = PlanStatus::kFound;
    result.cells = {start};
    return result;
  }

  const SearchGrid grid(costmap, options);
  const double resolution = grid.resolution();
  const int64_t n = grid.padded_size();
  assert(n <= std::numeric_limits<int32_t>::max());
  const int64_t start_p = grid.Padded(start.x, start.y);
  const int64_t goal_p = grid.Padded(goal.x, goal.y);
  std::vector<double> g(static_cast<size_t>(n), kInfinity);
  std::vector<int32_t> parent(static_cast<size_t>(n), -1);
  std::vector<uint8_t> closed(static_cast<size_t>(n), 0);

  OpenList open = MakeOpenList(4096);
  g[start_p] = 0.0;
  const double h0 = resolution * Octile(goal.x - start.x, goal.y - start.y);
  open.push({Key(h0), static_cast<float>(h0), static_cast<int32_t>(start_p)});
  int64_t expansions = 0;
  bool reached = false;
  while (!open.empty()) {
    const OpenEntry top = open.top();
    open.pop();
    const int64_t p = top.index;
    if (closed[p]) continue;
    if (expansions++ % kDeadlineCheckInterval == 0 && options.deadline.Expired()) {
      result.status = PlanStatus::kDeadline;
      return result;
    }
    if (p == goal_p) {
      reached = true;
      break;
    }
    closed[p] = 1;
    const Cell here = grid.CellOfPadded(p);
    const double g_here = g[p];
    grid.ForEachMove(p, [&](int64_t next, int k, double step) {
      if (closed[next]) return;
      const double g_next = g_here + step;
      if (g_next >= g[next]) return;
      g[next] = g_next;
      parent[next] = static_cast<int32_t>(p);
      const double h =
          resolution * Octile(goal.x - here.x - kMoves[k].dx, goal.y - here.y - kMoves[k].dy);
      open.push({Key(g_next + h), static_cast<float>(h), static_cast<int32_t>(next)});
    });
  }
  if (!reached) {
    result.status = PlanStatus::kNoPath;
    return result;
  }

  for (int64_t p = goal_p; p >= 0; p = parent[p]) result.cells.push_back(grid.CellOfPadded(p));
  std::reverse(result.cells.begin(), result.cells.end());
  assert(result.cells.front() == start);
  result.status = PlanStatus::kFound;
  result.length_m = CellPathLength(result.cells, resolution);
  result.cost_m = g[goal_p];
  return result;
}

bool DistanceField::Reachable(Cell c) const { return geometry.Contains(c) && std::isfinite(At(c)); }

DistanceField ComputeDistanceField(const Costmap& costmap, Cell source,
                                   const PlanOptions& options) {
  const GridGeometry& geometry = costmap.geometry();
  DistanceField field;
  field.geometry = geometry;
  field.cost.assign(static_cast<size_t>(geometry.cell_count()),
                    std::numeric_limits<float>::infinity());
  if (!costmap.IsTraversable(source, options.allow_unknown)) return field;

  const SearchGrid grid(costmap, options);
  const int64_t n = grid.padded_size();
  assert(n <= std::numeric_limits<int32_t>::max());
  std::vector<double> g(static_cast<size_t>(n), kInfinity);
  std::vector<uint8_t> closed(static_cast<size_t>(n), 0);
  OpenList open = MakeOpenList(4096);
  const int64_t source_p = grid.Padded(source.x, source.y);
  g[source_p] = 0.0;
  open.push({0, 0.0f, static_cast<int32_t>(source_p)});
  int64_t expansions = 0;
  while (!open.empty()) {
    const OpenEntry top = open.top();
    open.pop();
    const int64_t p = top.index;
    if (closed[p]) continue;
    if (expansions++ % kDeadlineCheckInterval == 0 && options.deadline.Expired()) {
      field.complete = false;
      break;
    }
    closed[p] = 1;
    field.cost[geometry.IndexOf(grid.CellOfPadded(p))] = static_cast<float>(g[p]);
    const double g_here = g[p];
    grid.ForEachMove(p, [&](int64_t next, int, double step) {
      if (closed[next]) return;
      const double g_next = g_here + step;
      if (g_next >= g[next]) return;
      g[next] = g_next;
      open.push({Key(g_next), 0.0f, static_cast<int32_t>(next)});
    });
  }
  return field;
}

}  // namespace vorex
