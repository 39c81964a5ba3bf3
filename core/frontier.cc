#include "core/frontier.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/grid_search.h"

namespace vorex {
namespace {

using grid_search::kEightNeighbours;
using grid_search::kFourNeighbours;
using grid_search::Offset;

bool IsFreeValue(int8_t v) { return v >= 0 && v < OccupancyGrid::kObstacleThreshold; }

// A flat-array view of an occupancy grid and the cell classes frontier search needs.
class FrontierGrid {
 public:
  explicit FrontierGrid(const OccupancyGrid& map)
      : w_(map.geometry().width()), h_(map.geometry().height()), occupancy_(map.data()) {}

  GridSize size() const { return {w_, h_}; }
  bool InGrid(int x, int y) const { return x >= 0 && y >= 0 && x < w_ && y < h_; }
  int64_t Index(int x, int y) const { return int64_t{y} * w_ + x; }

  bool IsFree(int64_t i) const { return IsFreeValue(occupancy_[i]); }
  // Unknown with a free 4-neighbour.
  bool IsFrontier(int64_t i) const {
    if (occupancy_[i] >= 0) return false;
    const int x = static_cast<int>(i % w_);
    const int y = static_cast<int>(i / w_);
    for (const Offset d : kFourNeighbours) {
      if (InGrid(x + d.dx, y + d.dy) && IsFree(Index(x + d.dx, y + d.dy))) return true;
    }
    return false;
  }
  // Calls "visit(index)" for each in-grid neighbour of cell "c" in "neighbours".
  template <size_t N, typename Visit>
  void ForEachNeighbour(Cell c, const std::array<Offset, N>& neighbours, Visit&& visit) const {
    for (const Offset d : neighbours) {
      if (InGrid(c.x + d.dx, c.y + d.dy)) visit(Index(c.x + d.dx, c.y + d.dy));
    }
  }

 private:
  int w_;
  int h_;
  const std::vector<int8_t>& occupancy_;
};

// Sets "label" in "labels" on "seeds" (row-major indices, taken whatever "admit" says) and on
// every cell 4-connected to them through cells for which "admit(index)" holds, leaving every
// other cell as it was. On return "queue" holds the filled cells in visiting order.
template <typename Label, typename Admit>
void Fill(GridSize size, std::span<const int32_t> seeds, Label label, std::vector<Label>& labels,
          std::vector<int32_t>& queue, Admit&& admit) {
  queue.clear();
  for (int32_t s : seeds) {
    if (labels[s] == label) continue;
    labels[s] = label;
    queue.push_back(s);
  }
  grid_search::FloodFill(size, queue, [&](int32_t, int32_t j) {
    if (labels[j] == label || !admit(j)) return false;
    labels[j] = label;
    return true;
  });
}

// A frontier of the sorted cell indices "cluster": its cells and their centroid.
Frontier MakeFrontier(const GridGeometry& geometry, std::span<const int32_t> cluster) {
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
  f.centroid = geometry.CenterAt(mean_x, mean_y);
  return f;
}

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

double DistanceToCentroid(const GridGeometry& geometry, const Frontier& f, int64_t i) {
  return Distance(geometry.CenterOf(geometry.CellAt(i)), f.centroid);
}

}  // namespace

std::vector<Frontier> ClusterFrontiers(const OccupancyGrid& map, const FrontierOptions& options) {
  const FrontierGrid grid(map);
  const int64_t n = map.geometry().cell_count();
  std::vector<Frontier> frontiers;
  if (n == 0) return frontiers;
  assert(n <= std::numeric_limits<int32_t>::max());
  // Buffers reused across calls on one thread: fresh pages cost more than the search itself.
  thread_local std::vector<uint8_t> visited;
  thread_local std::vector<int32_t> cluster;
  visited.assign(static_cast<size_t>(n), 0);
  // Clusters by 8-connectivity in index order: each cluster is found from its smallest index,
  // so the clusters come out sorted.
  for (int32_t start = 0; start < n; ++start) {
    if (visited[start] || !grid.IsFrontier(start)) continue;
    visited[start] = 1;
    cluster.assign(1, start);
    auto enter = [&](int32_t, int32_t j) {
      if (visited[j] || !grid.IsFrontier(j)) return false;
      visited[j] = 1;
      return true;
    };
    grid_search::FloodFill(grid.size(), cluster, enter, kEightNeighbours);
    if (static_cast<int>(cluster.size()) < options.min_cluster_size) continue;
    std::sort(cluster.begin(), cluster.end());
    frontiers.push_back(MakeFrontier(map.geometry(), cluster));
  }
  return frontiers;
}

void FrontierGoalChooser::Reset(const OccupancyGrid& map, const Costmap& costmap,
                                std::span<const Cell> robot_cells) {
  assert(costmap.geometry() == map.geometry());
  map_ = &map;
  costmap_ = &costmap;
  components_labelled_ = false;
  const GridGeometry& geometry = map.geometry();
  assert(geometry.cell_count() <= std::numeric_limits<int32_t>::max());
  queue_.reserve(static_cast<size_t>(geometry.cell_count()));
  reachable_.assign(static_cast<size_t>(geometry.cell_count()), 0);
  std::vector<int32_t> seeds;
  for (Cell c : robot_cells) {
    if (geometry.Contains(c)) seeds.push_back(static_cast<int32_t>(geometry.IndexOf(c)));
  }
  const FrontierGrid grid(map);
  const std::vector<uint8_t>& cost = costmap.data();
  Fill(geometry.size(), seeds, uint8_t{1}, reachable_, queue_,
       [&](int32_t j) { return cost[j] < Costmap::kInscribed && grid.IsFree(j); });
}

bool FrontierGoalChooser::IsGoal(int64_t i) const {
  // A robot centre may go here on known ground: costmap traversable without unknown, map free.
  return reachable_[i] == 1 && costmap_->data()[i] < Costmap::kInscribed &&
         IsFreeValue(map_->data()[i]);
}

bool FrontierGoalChooser::IsReachable(Cell c) const {
  return map_ != nullptr && map_->geometry().Contains(c) && IsGoal(map_->geometry().IndexOf(c));
}

std::optional<Cell> FrontierGoalChooser::GoalOf(const Frontier& frontier) {
  if (map_ == nullptr) return std::nullopt;
  int64_t goal = NearestTouching(frontier);
  if (goal < 0) goal = NearestInBorderedSpace(frontier);
  if (goal < 0) return std::nullopt;
  return map_->geometry().CellAt(goal);
}

int64_t FrontierGoalChooser::NearestTouching(const Frontier& frontier) const {
  const FrontierGrid grid(*map_);
  Nearest best;
  for (const Cell c : frontier.cells) {
    grid.ForEachNeighbour(c, kEightNeighbours, [&](int64_t j) {
      if (IsGoal(j)) best.Offer(DistanceToCentroid(map_->geometry(), frontier, j), j);
    });
  }
  return best.index;
}

// The robot can get into that space, but not up to the frontier, e.g. through a doorway
// narrower than the robot's inscribed radius. Searched in square rings around the centroid's
// cell, which stop once no nearer cell can come.
int64_t FrontierGoalChooser::NearestInBorderedSpace(const Frontier& frontier) {
  if (!components_labelled_) LabelComponents();
  const GridGeometry& geometry = map_->geometry();
  const FrontierGrid grid(*map_);
  std::vector<int32_t> bordering;
  for (const Cell c : frontier.cells) {
    grid.ForEachNeighbour(c, kFourNeighbours, [&](int64_t j) {
      const int32_t label = component_[j];
      if (label >= 0 && component_has_goal_[label]) bordering.push_back(label);
    });
  }
  std::sort(bordering.begin(), bordering.end());
  bordering.erase(std::unique(bordering.begin(), bordering.end()), bordering.end());
  Nearest best;
  if (bordering.empty()) return best.index;
  const Cell centre = geometry.UnboundedCellOf(frontier.centroid);
  const int max_ring = std::max(geometry.width(), geometry.height()) + 1;
  for (int r = 0; r <= max_ring; ++r) {
    // Every cell of ring "r" is at least (r - 0.5) cells from the centroid.
    if (best.index >= 0 && geometry.LengthOf(r - 0.5) > best.distance) break;
    for (int dy = -r; dy <= r; ++dy) {
      const int y = centre.y + dy;
      if (y < 0 || y >= geometry.height()) continue;
      const int step = (dy == -r || dy == r) ? 1 : 2 * r;
      for (int dx = -r; dx <= r; dx += std::max(step, 1)) {
        const int x = centre.x + dx;
        if (x < 0 || x >= geometry.width()) continue;
        const int64_t j = grid.Index(x, y);
        if (IsGoal(j) && std::binary_search(bordering.begin(), bordering.end(), component_[j])) {
          best.Offer(DistanceToCentroid(geometry, frontier, j), j);
        }
      }
    }
  }
  return best.index;
}

// Components of free space (4-connected), and which of them hold a goal cell.
void FrontierGoalChooser::LabelComponents() {
  const FrontierGrid grid(*map_);
  const int64_t n = map_->geometry().cell_count();
  component_.assign(static_cast<size_t>(n), -1);
  component_has_goal_.clear();
  int32_t next = 0;
  for (int32_t i = 0; i < n; ++i) {
    if (component_[i] >= 0 || !grid.IsFree(i)) continue;
    const int32_t seed[1] = {i};
    Fill(grid.size(), seed, next, component_, queue_, [&](int32_t j) { return grid.IsFree(j); });
    bool has_goal = false;
    for (int32_t j : queue_) has_goal = has_goal || IsGoal(j);
    component_has_goal_.push_back(has_goal ? 1 : 0);
    ++next;
  }
  components_labelled_ = true;
}

std::vector<Frontier> FindFrontiers(const OccupancyGrid& map, const Costmap& costmap,
                                    std::span<const Cell> robot_cells,
                                    const FrontierOptions& options) {
  std::vector<Frontier> frontiers = ClusterFrontiers(map, options);
  if (frontiers.empty()) return frontiers;
  // Reused across calls on one thread, for its buffers.
  thread_local FrontierGoalChooser chooser;
  chooser.Reset(map, costmap, robot_cells);
  for (Frontier& f : frontiers) f.nearest_reachable = chooser.GoalOf(f);
  return frontiers;
}

}  // namespace vorex
