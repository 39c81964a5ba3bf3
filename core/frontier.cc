#include "core/frontier.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vorex {
namespace {

constexpr int kDx4[4] = {1, 0, -1, 0};
constexpr int kDy4[4] = {0, 1, 0, -1};
constexpr int kDx8[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy8[8] = {0, 1, 1, 1, 0, -1, -1, -1};

bool IsFreeValue(int8_t v) { return v >= 0 && v < OccupancyGrid::kObstacleThreshold; }

// Flat-array views of the two maps and the cell classes FindFrontiers needs.
class FrontierGrid {
 public:
  FrontierGrid(const OccupancyGrid& map, const Costmap& costmap)
      : geometry_(map.geometry()),
        w_(geometry_.width()),
        h_(geometry_.height()),
        occupancy_(map.data()),
        cost_(costmap.data()) {
    assert(costmap.geometry() == map.geometry());
  }

  const GridGeometry& geometry() const { return geometry_; }
  int width() const { return w_; }
  int height() const { return h_; }
  int64_t size() const { return int64_t{w_} * h_; }
  bool InGrid(int x, int y) const { return x >= 0 && y >= 0 && x < w_ && y < h_; }
  int64_t Index(int x, int y) const { return int64_t{y} * w_ + x; }

  bool IsFree(int64_t i) const { return IsFreeValue(occupancy_[i]); }
  // A robot centre may go here on known ground: costmap traversable without unknown, map free.
  bool IsPassable(int64_t i) const { return cost_[i] < Costmap::kInscribed && IsFree(i); }
  bool IsFrontier(int x, int y) const {
    if (occupancy_[Index(x, y)] >= 0) return false;
    for (int k = 0; k < 4; ++k) {
      const int nx = x + kDx4[k];
      const int ny = y + kDy4[k];
      if (InGrid(nx, ny) && IsFree(Index(nx, ny))) return true;
    }
    return false;
  }

 private:
  GridGeometry geometry_;
  int w_;
  int h_;
  const std::vector<int8_t>& occupancy_;
  const std::vector<uint8_t>& cost_;
};

// Breadth-first fill over 4-neighbours for which "admit(index)" holds, from "seeds" (taken
// whatever "admit" says), writing "label" into "labels" and leaving every other cell as it was.
// On return "queue" holds the filled cells in visiting order.
template <typename Label, typename Admit>
void Fill(const FrontierGrid& grid, std::span<const int32_t> seeds, Label label,
          std::vector<Label>& labels, std::vector<int32_t>& queue, Admit&& admit) {
  queue.clear();
  for (int32_t s : seeds) {
    if (labels[s] == label) continue;
    labels[s] = label;
    queue.push_back(s);
  }
  for (size_t head = 0; head < queue.size(); ++head) {
    const int32_t i = queue[head];
    const int x = i % grid.width();
    const int y = i / grid.width();
    for (int k = 0; k < 4; ++k) {
      const int nx = x + kDx4[k];
      const int ny = y + kDy4[k];
      if (!grid.InGrid(nx, ny)) continue;
      const int32_t j = static_cast<int32_t>(grid.Index(nx, ny));
      if (labels[j] == label || !admit(j)) continue;
      labels[j] = label;
      queue.push_back(j);
    }
  }
}

// Buffers reused across calls on one thread: fresh pages cost more than the search itself.
struct Scratch {
  std::vector<uint8_t> reachable;
  std::vector<uint8_t> visited;
  std::vector<int32_t> component;
  std::vector<uint8_t> component_has_goal;
  std::vector<int32_t> queue;
  std::vector<int32_t> cluster;

  static Scratch& ForThisThread() {
    thread_local Scratch scratch;
    return scratch;
  }
};

// The best candidate so far: smallest distance to the centroid, then smallest index.
struct Nearest {
  double distance = std::numeric_limits<double>::infinity();  // [m]
  int64_t index = -1;
  void Offer(double d, int64_t i) {
    if (d < distance || (d == distance && i < index)) {
      distance = d;
      index = i;
    }
  }
};

}  // namespace

std::vector<Frontier> FindFrontiers(const OccupancyGrid& map, const Costmap& costmap,
                                    std::span<const Cell> robot_cells,
                                    const FrontierOptions& options) {
  const FrontierGrid grid(map, costmap);
  const GridGeometry& geometry = grid.geometry();
  const int64_t n = grid.size();
  const int w = grid.width();
  std::vector<Frontier> frontiers;
  if (n == 0) return frontiers;
  assert(n <= std::numeric_limits<int32_t>::max());
  Scratch& scratch = Scratch::ForThisThread();
  std::vector<int32_t>& queue = scratch.queue;
  queue.reserve(static_cast<size_t>(n));

  // Reachable known ground: 1 where connected to a robot cell.
  std::vector<uint8_t>& reachable = scratch.reachable;
  reachable.assign(static_cast<size_t>(n), 0);
  std::vector<int32_t> seeds;
  for (Cell c : robot_cells) {
    if (geometry.Contains(c)) seeds.push_back(static_cast<int32_t>(geometry.IndexOf(c)));
  }
  Fill(grid, seeds, uint8_t{1}, reachable, queue, [&](int32_t j) { return grid.IsPassable(j); });
  auto is_goal = [&](int64_t i) { return reachable[i] == 1 && grid.IsPassable(i); };

  // Components of free space (4-connected), labelled only if some cluster needs them.
  std::vector<int32_t>& component = scratch.component;
  std::vector<uint8_t>& component_has_goal = scratch.component_has_goal;
  bool components_labelled = false;
  auto label_components = [&]() {
    component.assign(static_cast<size_t>(n), -1);
    component_has_goal.clear();
    int32_t next = 0;
    for (int32_t i = 0; i < n; ++i) {
      if (component[i] >= 0 || !grid.IsFree(i)) continue;
      const int32_t seed[1] = {i};
      Fill(grid, seed, next, component, queue, [&](int32_t j) { return grid.IsFree(j); });
      bool has_goal = false;
      for (int32_t j : queue) has_goal = has_goal || is_goal(j);
      component_has_goal.push_back(has_goal ? 1 : 0);
      ++next;
    }
    components_labelled = true;
  };

  // Frontier cells, clustered by 8-connectivity in index order: each cluster is found from its
  // smallest index, so the clusters come out sorted.
  std::vector<uint8_t>& visited = scratch.visited;
  visited.assign(static_cast<size_t>(n), 0);
  std::vector<int32_t>& cluster = scratch.cluster;
  for (int32_t start = 0; start < n; ++start) {
    if (visited[start]) continue;
    const int sx = static_cast<int>(start % w);
    const int sy = static_cast<int>(start / w);
    if (!grid.IsFrontier(sx, sy)) continue;
    cluster.clear();
    visited[start] = 1;
    cluster.push_back(start);
    for (size_t head = 0; head < cluster.size(); ++head) {
      const int x = static_cast<int>(cluster[head] % w);
      const int y = static_cast<int>(cluster[head] / w);
      for (int k = 0; k < 8; ++k) {
        const int nx = x + kDx8[k];
        const int ny = y + kDy8[k];
        if (!grid.InGrid(nx, ny)) continue;
        const int32_t j = static_cast<int32_t>(grid.Index(nx, ny));
        if (visited[j] || !grid.IsFrontier(nx, ny)) continue;
        visited[j] = 1;
        cluster.push_back(j);
      }
    }
    if (static_cast<int>(cluster.size()) < options.min_cluster_size) continue;
    std::sort(cluster.begin(), cluster.end());

    Frontier f;
    f.cells.reserve(cluster.size());
    double sum_x = 0.0;
    double sum_y = 0.0;
    for (int32_t i : cluster) {
      const Cell c = geometry.CellAt(i);
      f.cells.push_back(c);
      sum_x += c.x;
      sum_y += c.y;
    }
    const double mean_x = sum_x / cluster.size();  // [cells]
    const double mean_y = sum_y / cluster.size();
    const double res = geometry.resolution();
    f.centroid = {geometry.origin().x + (mean_x + 0.5) * res,
                  geometry.origin().y + (mean_y + 0.5) * res};
    auto distance_to_centroid = [&](int64_t i) {
      return Distance(geometry.CenterOf(geometry.CellAt(i)), f.centroid);
    };

    // First choice: a goal cell touching the cluster (8-neighbour of one of its cells).
    Nearest best;
    for (int32_t i : cluster) {
      const int x = static_cast<int>(i % w);
      const int y = static_cast<int>(i / w);
      for (int k = 0; k < 8; ++k) {
        const int nx = x + kDx8[k];
        const int ny = y + kDy8[k];
        if (!grid.InGrid(nx, ny)) continue;
        const int64_t j = grid.Index(nx, ny);
        if (is_goal(j)) best.Offer(distance_to_centroid(j), j);
      }
    }

    // Otherwise: the nearest goal cell in the free space the cluster borders (the robot can get
    // into that space, but not up to the frontier, e.g. through a doorway narrower than the
    // robot's inscribed radius). Searched in square rings around the centroid's cell.
    if (best.index < 0) {
      if (!components_labelled) label_components();
      std::vector<int32_t> bordering;
      for (int32_t i : cluster) {
        const int x = static_cast<int>(i % w);
        const int y = static_cast<int>(i / w);
        for (int k = 0; k < 4; ++k) {
          const int nx = x + kDx4[k];
          const int ny = y + kDy4[k];
          if (!grid.InGrid(nx, ny)) continue;
          const int32_t label = component[grid.Index(nx, ny)];
          if (label >= 0 && component_has_goal[label]) bordering.push_back(label);
        }
      }
      std::sort(bordering.begin(), bordering.end());
      bordering.erase(std::unique(bordering.begin(), bordering.end()), bordering.end());
      if (!bordering.empty()) {
        const Cell centre = geometry.UnboundedCellOf(f.centroid);
        const int max_ring = std::max(grid.width(), grid.height()) + 1;
        for (int r = 0; r <= max_ring; ++r) {
          // Every cell of ring "r" is at least (r - 0.5) cells from the centroid.
          if (best.index >= 0 && (r - 0.5) * res > best.distance) break;
          for (int dy = -r; dy <= r; ++dy) {
            const int y = centre.y + dy;
            if (y < 0 || y >= grid.height()) continue;
            const int step = (dy == -r || dy == r) ? 1 : 2 * r;
            for (int dx = -r; dx <= r; dx += std::max(step, 1)) {
              const int x = centre.x + dx;
              if (x < 0 || x >= w) continue;
              const int64_t j = grid.Index(x, y);
              if (!is_goal(j) ||
                  !std::binary_search(bordering.begin(), bordering.end(), component[j])) {
                continue;
              }
              best.Offer(distance_to_centroid(j), j);
            }
          }
        }
      }
    }
    if (best.index >= 0) f.nearest_reachable = geometry.CellAt(best.index);
    frontiers.push_back(std::move(f));
  }
  return frontiers;
}

}  // namespace vorex
