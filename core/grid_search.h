#pragma once
// Internal: the pieces every grid search of vorex shares (A*, the distance field and the geodesic
// Voronoi partition in core/, frontier search, the simulator's start sampling, the action
// transform's reachability fill): neighbour sets, move lengths and step weights, path-cost keys,
// and the breadth-first (by default 4-connected) flood fill. Not part of core's interface for other
// layers' users: it may change with the searches it serves. Nothing here allocates except the
// fill's queue.

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "core/astar.h"
#include "core/costmap.h"
#include "core/grid_geometry.h"

namespace vorex::grid_search {

// One move on the grid [cells].
struct Offset {
  int dx;
  int dy;
};

// The 4 orthogonal moves: +x, +y, -x, -y.
inline constexpr std::array<Offset, 4> kFourNeighbours = {{{1, 0}, {0, 1}, {-1, 0}, {0, -1}}};
// The 8 moves, the orthogonal ones first (as kFourNeighbours), then the diagonals (1, 1),
// (-1, 1), (-1, -1), (1, -1): diagonal k (4..7) passes orthogonals k - 4 and (k - 3) % 4. The
// order fixes how A* breaks ties between equal-cost paths.
inline constexpr std::array<Offset, 8> kEightNeighbours = {
    {{1, 0}, {0, 1}, {-1, 0}, {0, -1}, {1, 1}, {-1, 1}, {-1, -1}, {1, -1}}};
// The 4 orthogonal moves in the order -x, +x, -y, +y: the order of the seeded start sampling in
// sim/world.cc, whose draws depend on the order in which its search reaches cells.
inline constexpr std::array<Offset, 4> kFourNeighboursWestFirst = {
    {{-1, 0}, {1, 0}, {0, -1}, {0, 1}}};

// The length of one move [m] on a grid of "resolution" [m/cell]: resolution orthogonally,
// resolution * sqrt 2 diagonally.
inline double MoveLength(double resolution, bool diagonal) {
  return diagonal ? resolution * std::numbers::sqrt2 : resolution;
}
// MoveLength of each move of kEightNeighbours [m].
inline std::array<double, 8> MoveLengths(double resolution) {
  std::array<double, 8> length;
  for (int k = 0; k < 8; ++k) {
    length[k] = MoveLength(resolution, kEightNeighbours[k].dx != 0 && kEightNeighbours[k].dy != 0);
  }
  return length;
}

// Step weights by cost value for "options" (PlanOptions::cost_weight): a step into a cell of
// cost c costs its length times weight[c] (1 + cost_weight * c, rounded to float); a negative
// weight marks cells that may not be entered (inscribed and lethal, and unknown unless
// "options.allow_unknown", in which case unknown weighs as "options.unknown_cost" clamped to
// 0..252). "options.cost_weight" >= 0.
inline std::array<float, 256> StepWeights(const PlanOptions& options) {
  assert(options.cost_weight >= 0.0);
  std::array<float, 256> weight;
  for (int c = 0; c < 256; ++c) {
    weight[c] = c < Costmap::kInscribed ? static_cast<float>(1.0 + options.cost_weight * c) : -1.0f;
  }
  if (options.allow_unknown) {
    const double unknown_cost = std::clamp(options.unknown_cost, 0, 252);
    weight[Costmap::kNoInformation] = static_cast<float>(1.0 + options.cost_weight * unknown_cost);
  }
  return weight;
}

// Path costs [m] are ordered by Key(cost), the cost quantised to kKeyQuantum, so that sums
// equal in exact arithmetic compare equal despite rounding.
inline constexpr double kKeyQuantum = 1e-9;  // [m]
// std::llround(cost / kKeyQuantum) (half away from zero), without the call where cost >= 0: the
// truncation and the fraction are exact in double arithmetic.
inline int64_t Key(double cost) {
  const double q = cost / kKeyQuantum;
  if (!(q >= 0.0 && q < 0x1p62)) return std::llround(q);
  int64_t k = static_cast<int64_t>(q);
  if (q - static_cast<double>(k) >= 0.5) ++k;
  return k;
}

// A search reads its deadline at the first and then once per this many expansions.
inline constexpr int64_t kDeadlineCheckInterval = 4096;

// The 8-connected moves out of a cell over one costmap and one set of options, without corner
// cutting: the move model of PlanPath, ComputeDistanceField and GeodesicVoronoi.
class MoveModel {
 public:
  // "costmap" must outlive the model.
  MoveModel(const Costmap& costmap, const PlanOptions& options)
      : cost_(costmap.data().data()),
        width_(costmap.geometry().width()),
        height_(costmap.geometry().height()),
        weight_(StepWeights(options)),
        length_(MoveLengths(costmap.geometry().resolution())) {
    for (int k = 0; k < 8; ++k) {
      offset_[k] = kEightNeighbours[k].dx + int64_t{kEightNeighbours[k].dy} * width_;
    }
  }

  // The cheapest and the dearest step into an enterable cell [m].
  double min_step() const {
    double lo = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 8; ++k) {
      for (const float w : weight_) {
        if (w >= 0.0f) lo = std::min(lo, length_[k] * w);
      }
    }
    return lo;
  }
  double max_step() const {
    double hi = 0.0;
    for (int k = 0; k < 8; ++k) {
      for (const float w : weight_) hi = std::max(hi, length_[k] * w);
    }
    return hi;
  }

  // Calls "relax(next, k, step_cost [m])" for every move k of kEightNeighbours out of cell
  // (x, y), row-major index "i", into an enterable cell with index "next", the orthogonal moves
  // first; a diagonal move only when both orthogonal cells it passes are enterable. step_cost is
  // the move's length times the entered cell's weight.
  template <typename Relax>
  [[gnu::always_inline]] void ForEachMove(int x, int y, int64_t i, Relax&& relax) const {
    bool enterable[4];
    for (int k = 0; k < 4; ++k) {
      enterable[k] = false;
      const int nx = x + kEightNeighbours[k].dx;
      const int ny = y + kEightNeighbours[k].dy;
      if (nx < 0 || ny < 0 || nx >= width_ || ny >= height_) continue;
      const float w = weight_[cost_[i + offset_[k]]];
      if (w < 0.0f) continue;
      enterable[k] = true;
      relax(i + offset_[k], k, length_[k] * w);
    }
    for (int k = 4; k < 8; ++k) {
      if (!enterable[k - 4] || !enterable[(k - 3) % 4]) continue;
      const float w = weight_[cost_[i + offset_[k]]];
      if (w >= 0.0f) relax(i + offset_[k], k, length_[k] * w);
    }
  }

 private:
  const uint8_t* cost_;
  int width_;
  int height_;
  std::array<float, 256> weight_;
  std::array<double, 8> length_;
  std::array<int64_t, 8> offset_;
};

// Breadth-first fill over a grid of "size", 4-connected unless "neighbours" says otherwise:
// "queue" holds the row-major indices of the seeds on entry (already marked by the caller).
// Each cell "i" of the queue is taken in order, and for each in-grid neighbour "j" of it, in the
// order of "neighbours", "enter(i, j)" is called: it marks "j" and returns true to append "j" to
// the queue, or returns false to leave it. On return "queue" holds the seeds and every cell
// entered, in visiting order. O(cells entered).
template <typename Index, typename Enter, size_t N = 4>
void FloodFill(GridSize size, std::vector<Index>& queue, Enter&& enter,
               const std::array<Offset, N>& neighbours = kFourNeighbours) {
  for (size_t head = 0; head < queue.size(); ++head) {
    const Index i = queue[head];
    const int x = static_cast<int>(i % size.width);
    const int y = static_cast<int>(i / size.width);
    for (const Offset d : neighbours) {
      const int nx = x + d.dx;
      const int ny = y + d.dy;
      if (nx < 0 || ny < 0 || nx >= size.width || ny >= size.height) continue;
      const Index j = static_cast<Index>(static_cast<Index>(ny) * size.width + nx);
      if (enter(i, j)) queue.push_back(j);
    }
  }
}

}  // namespace vorex::grid_search
