#include "policy/joint_planner.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <queue>
#include <span>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

#include "core/box_counts.h"
#include "core/costmap.h"
#include "core/coverage.h"
#include "policy/exploration_snapshot.h"
#include "policy/wall_prediction.h"

namespace vorex {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr float kUnreached = std::numeric_limits<float>::infinity();

// A viewpoint a robot may be sent to.
struct Candidate {
  Point2 point;  // [m], the centre of its map cell
  int coarse;    // its travel-cost cell
};

// One robot's option in a round: a candidate with its travel time and estimated gain.
struct Option {
  Point2 point;
  int coarse = -1;
  double time_s = 0.0;
  double gain = 0.0;  // [m^2] seen from the viewpoint, on the open cells it was rated against
};

// A candidate list rated against one decision's open cells: per candidate an upper bound of
// its gain from the cell counts around it, and (computed on first use) its gain itself. Both
// bound every later gain of the decision's simulation, whose open cells only shrink.
struct RatedCandidates {
  std::vector<Candidate> candidates;
  std::vector<double> box_bound;  // [m^2]
  std::vector<double> root_gain;  // [m^2]; NaN until computed
};

// The cells rays from a cell's centre pass, as offsets from that cell, and per cell the area
// [m^2] its samples stand for: "rays" rays sampled every "dr" [m] from "r0" [m] up to "range".
// Every sensing point of the model is a cell centre, so one table serves them all.
struct RayTable {
  struct Step {
    int dx;
    int dy;
    double area;
    double r;  // [m] from the ray's origin to its first sample in this cell
  };
  std::vector<size_t> begin;  // per ray, into "steps"; one more at the end
  std::vector<Step> steps;

  RayTable(const GridGeometry& g, int rays, double r0, double range) {
    const double dr = g.resolution();
    const double dtheta = 2.0 * std::numbers::pi / rays;
    for (int k = 0; k < rays; ++k) {
      begin.push_back(steps.size());
      const double angle = k * dtheta;
      const Point2 dir{std::cos(angle), std::sin(angle)};
      for (double r = r0; r < range; r += dr) {
        // In cells, from the centre (0.5, 0.5) of cell (0, 0).
        const int dx = static_cast<int>(std::floor(0.5 + r * dir.x / dr));
        const int dy = static_cast<int>(std::floor(0.5 + r * dir.y / dr));
        const double area = dtheta * r * dr;
        if (steps.size() > begin.back() && steps.back().dx == dx && steps.back().dy == dy) {
          steps.back().area += area;
        } else {
          steps.push_back({dx, dy, area, r});
        }
      }
    }
    begin.push_back(steps.size());
  }
};

double ParseNumber(const std::string& who, std::string_view key, std::string_view text) {
  const std::string s(text);
  size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size() || !std::isfinite(value)) {
    throw std::invalid_argument(who + ": " + std::string(key) + "=\"" + s + "\" is not a number");
  }
  return value;
}

}  // namespace

JointPlannerParams ParseJointPlannerParams(std::string_view spec, std::string_view name,
                                           JointPlannerParams defaults) {
  JointPlannerParams p = defaults;
  const size_t colon = spec.find(':');
  if (spec.substr(0, colon) != name) {
    throw std::invalid_argument("not " + std::string(name) + ": \"" + std::string(spec) + "\"");
  }
  const std::string who(name);
  std::string_view rest = colon == std::string_view::npos ? "" : spec.substr(colon + 1);
  while (!rest.empty()) {
    const size_t next = rest.find(':');
    const std::string_view item = rest.substr(0, next);
    rest = next == std::string_view::npos ? "" : rest.substr(next + 1);
    const size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      throw std::invalid_argument(who + ": expected key=value, got \"" + std::string(item) + "\"");
    }
    const std::string_view key = item.substr(0, eq);
    const double v = ParseNumber(who, key, item.substr(eq + 1));
    auto count = [&](int& field, int min) {
      if (v != std::floor(v) || v < min || v > 64) {
        throw std::invalid_argument(who + ": " + std::string(key) + " must be an integer in [" +
                                    std::to_string(min) + ", 64]");
      }
      field = static_cast<int>(v);
    };
    if (key == "options") {
      count(p.root_options, 1);
    } else if (key == "rollout_options") {
      count(p.rollout_options, 1);
    } else if (key == "rounds") {
      count(p.rollout_rounds, 0);
    } else if (key == "target") {
      if (!(v > 0.0 && v <= 1.0)) throw std::invalid_argument(who + ": target must be in (0, 1]");
      p.target_coverage = v;
    } else if (key == "path_spacing") {
      if (!(v > 0.0)) throw std::invalid_argument(who + ": path_spacing must be > 0");
      p.path_sense_spacing = v;
    } else if (key == "coarse") {
      if (!(v > 0.0 && v <= 1.0)) throw std::invalid_argument(who + ": coarse must be in (0, 1]");
      p.coarse_size = v;
    } else if (key == "overhead") {
      if (!(v >= 0.0)) throw std::invalid_argument(who + ": overhead must be >= 0");
      p.goal_overhead_s = v;
    } else if (key == "free_path") {
      if (!(v >= 0.0)) throw std::invalid_argument(who + ": free_path must be >= 0");
      p.free_path_depth = v;
    } else if (key == "depth") {
      if (!(v >= 0.0)) throw std::invalid_argument(who + ": depth must be >= 0");
      p.unknown_depth = v;
    } else if (key == "walls") {
      if (!(v >= 0.0 && v <= 1.0)) throw std::invalid_argument(who + ": walls must be in [0, 1]");
      p.wall_threshold = v;
    } else {
      throw std::invalid_argument(who + ": unknown parameter \"" + std::string(key) +
                                  "\" (known: options, rollout_options, rounds, target, "
                                  "path_spacing, coarse, overhead, depth, free_path, walls)");
    }
  }
  return p;
}

// A model grid's model of exploration: the inflated free space, its travel-cost grid and fields,
// the explorable area, the candidate viewpoints of the simulated rounds.
class planner_detail::Model {
 public:
  Model(const OccupancyGrid& grid, const JointPlannerParams& params, double radius,
        std::span<const Point2> positions)
      : grid_(grid),
        p_(params),
        g_(grid.geometry()),
        radius_(radius),
        unknown_depth_(p_.unknown_depth),
        explorable_(grid, positions),
        gain_rays_(g_, p_.gain_rays, 0.5 * g_.resolution(), p_.sensor_range),
        claim_rays_(g_, p_.claim_rays, 0.0, p_.sensor_range),
        path_rays_(g_, p_.path_claim_rays, 0.0, p_.sensor_range) {
    if (p_.free_path_depth > 0.0) {
      bin_depths_ = MeanFreePaths();
      for (double& d : bin_depths_) d *= p_.free_path_depth;
    }
    InflationParams inflation;
    inflation.robot_radius = radius + p_.safety_margin;
    model_costmap_ = InflateObstacles(grid, inflation);
    f_ = std::max(1, g_.RoundCells(p_.coarse_size));
    cw_ = (g_.width() + f_ - 1) / f_;
    ch_ = (g_.height() + f_ - 1) / f_;
    // A travel-cost cell is passable when any of its map cells is; its representative is the
    // passable one nearest its centre. With cells of at most 0.2 m and walls of at least 0.2 m
    // plus inflation on both sides, no wall lies between two neighbouring passable cells.
    rep_.assign(static_cast<size_t>(cw_) * ch_, -1);
    std::vector<int> rep_d2(rep_.size(), std::numeric_limits<int>::max());
    for (int y = 0; y < g_.height(); ++y) {
      for (int x = 0; x < g_.width(); ++x) {
        if (!model_costmap_.IsTraversable({x, y}, false)) continue;
        const int cx = x / f_, cy = y / f_;
        const int dx = 2 * (x - cx * f_) - (f_ - 1), dy = 2 * (y - cy * f_) - (f_ - 1);
        const size_t ci = static_cast<size_t>(cy) * cw_ + cx;
        if (dx * dx + dy * dy < rep_d2[ci]) {
          rep_d2[ci] = dx * dx + dy * dy;
          rep_[ci] = g_.IndexOf({x, y});
        }
      }
    }
    // The simulated rounds' candidates: per bin, the explorable passable cell nearest its
    // centre (the robots plan through unknown space, so any of them may be a later target).
    ForEachBinCell(
        [&](Cell c) { return model_costmap_.IsTraversable(c, false) && explorable_.Contains(c); },
        [&](Cell c) {
          all_bins_.push_back({g_.CenterOf(c), CoarseOf(c)});
        });
  }

  double radius() const { return radius_; }
  const ExplorableArea& explorable() const { return explorable_; }
  const Costmap& model_costmap() const { return model_costmap_; }
  const std::vector<Candidate>& all_bins() const { return all_bins_; }

  int CoarseOf(Cell c) const { return (c.y / f_) * cw_ + c.x / f_; }
  Point2 PointOf(int coarse) const { return g_.CenterOf(g_.CellAt(rep_[coarse])); }

  // The passable travel-cost cell nearest "p" within 0.6 m; -1 when none.
  int CoarseNear(Point2 p) const {
    const Cell fine = g_.UnboundedCellOf(p);
    const int cx = fine.x / f_, cy = fine.y / f_;
    const int r = std::max(1, g_.CeilCells(0.6) / f_);
    int best = -1;
    double best_d = kInfinity;
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const int x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= cw_ || y >= ch_ || rep_[y * cw_ + x] < 0) continue;
        const double d = Distance(PointOf(y * cw_ + x), p);
        if (d < best_d) {
          best_d = d;
          best = y * cw_ + x;
        }
      }
    }
    return best_d <= 0.6 + g_.LengthOf(f_) ? best : -1;
  }

  // Calls "take" for the cell nearest each "spacing" bin's centre among those "eligible".
  template <typename Eligible, typename Take>
  void ForEachBinCell(Eligible eligible, Take take) const {
    const int spacing = std::max(1, g_.RoundCells(p_.candidate_spacing));
    const int bins_x = (g_.width() + spacing - 1) / spacing;
    const int bins_y = (g_.height() + spacing - 1) / spacing;
    std::vector<int64_t> best_in_bin(static_cast<size_t>(bins_x) * bins_y, -1);
    std::vector<int> best_d2(best_in_bin.size(), std::numeric_limits<int>::max());
    for (int y = 0; y < g_.height(); ++y) {
      for (int x = 0; x < g_.width(); ++x) {
        if (!eligible(Cell{x, y})) continue;
        const int bx = x / spacing, by = y / spacing;
        const int dx = 2 * (x - bx * spacing) - (spacing - 1);
        const int dy = 2 * (y - by * spacing) - (spacing - 1);
        const size_t bin = static_cast<size_t>(by) * bins_x + bx;
        if (dx * dx + dy * dy < best_d2[bin]) {
          best_d2[bin] = dx * dx + dy * dy;
          best_in_bin[bin] = g_.IndexOf({x, y});
        }
      }
    }
    for (const int64_t index : best_in_bin) {
      if (index >= 0) take(g_.CellAt(index));
    }
  }

  // Path costs [m] from travel-cost cell "source" to every other one (8-connected, no corner
  // cutting), cached for as long as the model lives.
  const std::vector<float>& Field(int source) {
    if (const auto it = fields_.find(source); it != fields_.end()) return *it->second;
    if (static_cast<int>(fields_.size()) >= std::max(1, p_.field_cache)) {
      fields_.erase(order_.front());
      order_.pop_front();
    }
    auto field = std::make_unique<std::vector<float>>(rep_.size(), kUnreached);
    std::vector<float>& d = *field;
    const float straight = static_cast<float>(g_.LengthOf(f_));
    const float diagonal = straight * std::numbers::sqrt2_v<float>;
    using Entry = std::pair<float, int>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
    d[source] = 0.0f;
    queue.push({0.0f, source});
    while (!queue.empty()) {
      const auto [cost, i] = queue.top();
      queue.pop();
      if (cost > d[i]) continue;
      const int x = i % cw_, y = i / cw_;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int nx = x + dx, ny = y + dy;
          if (!Passable(nx, ny)) continue;
          if (dx != 0 && dy != 0 && (!Passable(nx, y) || !Passable(x, ny))) continue;
          const float next = cost + (dx != 0 && dy != 0 ? diagonal : straight);
          const int n = ny * cw_ + nx;
          if (next < d[n]) {
            d[n] = next;
            queue.push({next, n});
          }
        }
      }
    }
    order_.push_back(source);
    return *fields_.emplace(source, std::move(field)).first->second;
  }

  // The sensed points of the path to "target" down "field", one every path_sense_spacing
  // from the target's end (the target itself excluded), each with its path cost [m] from the
  // field's source.
  std::vector<std::pair<Point2, double>> PathPoints(const std::vector<float>& field,
                                                    int target) const {
    std::vector<std::pair<Point2, double>> points;
    double since = 0.0;
    int at = target;
    while (field[at] > 0.0f) {
      const int x = at % cw_, y = at / cw_;
      int next = -1;
      float next_cost = field[at];
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if ((dx == 0 && dy == 0) || !Passable(nx, ny)) continue;
          if (field[ny * cw_ + nx] < next_cost) {
            next_cost = field[ny * cw_ + nx];
            next = ny * cw_ + nx;
          }
        }
      }
      if (next < 0) break;
      since += field[at] - next_cost;
      at = next;
      if (since >= p_.path_sense_spacing) {
        points.emplace_back(PointOf(at), field[at]);
        since = 0.0;
      }
    }
    return points;
  }

  // [s] to drive a path of cost "path_m" [m].
  double TravelTime(double path_m) const {
    const double v = p_.max_speed, a = p_.acceleration;
    const double t = path_m >= v * v / a ? path_m / v + v / a : 2.0 * std::sqrt(path_m / a);
    return t + p_.goal_overhead_s;
  }
  // [s] of driving alone (no overhead) to path cost "path_m" [m] along a path.
  double DriveTime(double path_m) const { return TravelTime(path_m) - p_.goal_overhead_s; }

  // The area [m^2] of "open" cells a sensor at "from" (a cell centre) would see.
  double Gain(Point2 from, const std::vector<uint8_t>& open) const {
    double area = 0.0;
    Trace(gain_rays_, from, [&](int64_t i, double a) { area += open[i] ? a : 0.0; });
    return area;
  }

  // Clears in "open" every cell a sensor at "from" (a cell centre) with the viewpoint's rays
  // (or a path point's, when "path") would see; returns how many.
  int64_t Claim(Point2 from, bool path, std::vector<uint8_t>& open) const {
    int64_t cleared = 0;
    Trace(path ? path_rays_ : claim_rays_, from, [&](int64_t i, double) {
      cleared += open[i];
      open[i] = 0;
    });
    return cleared;
  }

 private:
  // Calls "visit(index, area)" for every cell of "table"'s rays from "from" up to the first
  // obstacle, the grid's edge, or unknown_depth past the ray's first kModelUnknown cell.
  template <typename Visit>
  void Trace(const RayTable& table, Point2 from, Visit visit) const {
    const Cell c = g_.UnboundedCellOf(from);
    const int w = g_.width(), h = g_.height();
    const std::vector<int8_t>& cells = grid_.data();
    for (size_t k = 0; k + 1 < table.begin.size(); ++k) {
      const double depth = DepthOf(table, k);
      const bool limited = std::isfinite(depth);
      double entered = -1.0;  // [m] where the ray met its first unknown cell
      for (size_t j = table.begin[k]; j < table.begin[k + 1]; ++j) {
        const RayTable::Step& step = table.steps[j];
        const int x = c.x + step.dx, y = c.y + step.dy;
        if (x < 0 || y < 0 || x >= w || y >= h) break;
        const int64_t i = static_cast<int64_t>(y) * w + x;
        const int8_t v = cells[static_cast<size_t>(i)];
        if (v == kOccupied) break;
        if (limited && v == kModelUnknown) {
          if (entered < 0.0) entered = step.r;
          if (step.r - entered > depth) break;
        }
        visit(i, step.area);
      }
    }
  }

  bool Passable(int x, int y) const {
    return x >= 0 && y >= 0 && x < cw_ && y < ch_ && rep_[y * cw_ + x] >= 0;
  }

  // Rays of the mean free path estimate, and its direction bins (a direction and its opposite
  // share one: a corridor is as open both ways).
  static constexpr int kFreePathRays = 36;
  static constexpr int kFreePathBins = kFreePathRays / 2;

  // Per direction bin, the mean free path [m] of rays through the model's known free cells
  // (free_path_depth), infinity where no ray met a wall.
  std::vector<double> MeanFreePaths() const {
    const std::vector<int8_t>& cells = grid_.data();
    const int w = g_.width(), h = g_.height();
    const int spacing = std::max(1, g_.RoundCells(1.0));
    const RayTable rays(g_, kFreePathRays, 0.0, p_.sensor_range);
    std::vector<int64_t> walls(kFreePathBins, 0);
    std::vector<double> metres(kFreePathBins, 0.0);
    for (int y = spacing / 2; y < h; y += spacing) {
      for (int x = spacing / 2; x < w; x += spacing) {
        if (cells[static_cast<size_t>(y) * w + x] != kFree) continue;
        for (size_t k = 0; k + 1 < rays.begin.size(); ++k) {
          double travelled = p_.sensor_range;
          const size_t bin = k % kFreePathBins;
          for (size_t j = rays.begin[k]; j < rays.begin[k + 1]; ++j) {
            const RayTable::Step& step = rays.steps[j];
            const int sx = x + step.dx, sy = y + step.dy;
            const int8_t v = sx < 0 || sy < 0 || sx >= w || sy >= h
                                 ? kModelUnknown
                                 : cells[static_cast<size_t>(sy) * w + sx];
            if (v == kFree) continue;
            travelled = step.r;
            walls[bin] += v == kOccupied;
            break;
          }
          metres[bin] += travelled;
        }
      }
    }
    std::vector<double> paths(kFreePathBins, kInfinity);
    for (int b = 0; b < kFreePathBins; ++b) {
      if (walls[b] > 0) paths[b] = metres[b] / static_cast<double>(walls[b]);
    }
    return paths;
  }

  // The unknown depth [m] of ray "k" of "table".
  double DepthOf(const RayTable& table, size_t k) const {
    if (bin_depths_.empty()) return unknown_depth_;
    const size_t rays = table.begin.size() - 1;
    const size_t bin = (k * kFreePathRays + rays / 2) / rays % kFreePathBins;
    return bin_depths_[bin];
  }

  const OccupancyGrid& grid_;
  const JointPlannerParams& p_;
  GridGeometry g_;
  double radius_;
  double unknown_depth_;
  std::vector<double> bin_depths_;  // per free path direction bin (free_path_depth); empty: none
  ExplorableArea explorable_;
  RayTable gain_rays_;
  RayTable claim_rays_;
  RayTable path_rays_;
  Costmap model_costmap_;
  int f_ = 1;
  int cw_ = 0;
  int ch_ = 0;
  std::vector<int64_t> rep_;  // per travel-cost cell: its representative map cell, -1 none
  std::vector<Candidate> all_bins_;
  std::unordered_map<int, std::unique_ptr<std::vector<float>>> fields_;
  std::deque<int> order_;  // fields_' sources, oldest first
};

namespace {

// One decision's search: the root state, the rated candidate lists, the simulation.
class Search {
 public:
  using Model = planner_detail::Model;

  // A robot as the simulation sees it.
  struct Robot {
    int coarse = -1;                    // where it is; -1: nowhere it can plan from
    std::optional<Option> in_progress;  // its goal, kept for the first round
    bool asking = false;
  };

  Search(Model& model, const JointPlannerParams& p, std::vector<uint8_t> open, int64_t need_cells,
         const GridGeometry& g)
      : model_(model), p_(p), g_(g), root_open_(std::move(open)), need_(need_cells) {}

  const std::vector<uint8_t>& root_open() const { return root_open_; }

  // Rates "candidates" against the root's open cells (dropping those that cannot reveal
  // min_gain in this decision).
  RatedCandidates Rate(const std::vector<Candidate>& candidates, const BoxCounts& counts) const {
    RatedCandidates rated;
    const int range_cells = g_.CeilCells(p_.sensor_range);
    const double cell_area = g_.AreaOf(1);
    for (const Candidate& c : candidates) {
      const auto cell = g_.CellOf(c.point);
      const double bound =
          static_cast<double>(counts.Around(cell->x, cell->y, range_cells)) * cell_area;
      if (bound < p_.min_gain) continue;
      rated.candidates.push_back(c);
      rated.box_bound.push_back(bound);
    }
    rated.root_gain.assign(rated.candidates.size(), std::numeric_limits<double>::quiet_NaN());
    return rated;
  }

  // The "k" best options of a robot at travel-cost cell "from" among "rated" by gain on "open"
  // per second of travel, best first.
  std::vector<Option> TopOptions(int from, RatedCandidates& rated, const std::vector<uint8_t>& open,
                                 int k) {
    std::vector<Option> top;
    if (from < 0) return top;
    const std::vector<float>& field = model_.Field(from);
    const Point2 position = model_.PointOf(from);
    struct Entry {
      size_t index;
      double time_s;
      double key;
    };
    std::vector<Entry> entries;
    for (size_t i = 0; i < rated.candidates.size(); ++i) {
      const Candidate& c = rated.candidates[i];
      const float cost = field[c.coarse];
      if (cost == kUnreached || Distance(c.point, position) < p_.min_goal_distance) continue;
      const double t = model_.TravelTime(cost);
      entries.push_back({i, t, rated.box_bound[i] / t});
    }
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
      return a.key != b.key ? a.key > b.key : a.index < b.index;
    });
    std::vector<double> scores;  // of "top", descending
    auto threshold = [&] { return static_cast<int>(top.size()) < k ? 0.0 : scores.back(); };
    for (const Entry& e : entries) {
      if (e.key <= threshold()) break;
      double& root_gain = rated.root_gain[e.index];
      const Candidate& c = rated.candidates[e.index];
      if (std::isnan(root_gain)) root_gain = model_.Gain(c.point, root_open_);
      if (root_gain / e.time_s <= threshold()) continue;
      const double gain = &open == &root_open_ ? root_gain : model_.Gain(c.point, open);
      if (gain < p_.min_gain) continue;
      const double score = gain / e.time_s;
      if (score <= threshold()) continue;
      // One option per neighbourhood: the best within option_separation of each other.
      bool dominated = false;
      for (size_t j = 0; j < top.size() && !dominated; ++j) {
        dominated = scores[j] >= score && Distance(top[j].point, c.point) < p_.option_separation;
      }
      if (dominated) continue;
      for (size_t j = top.size(); j-- > 0;) {
        if (Distance(top[j].point, c.point) < p_.option_separation) {
          top.erase(top.begin() + static_cast<std::ptrdiff_t>(j));
          scores.erase(scores.begin() + static_cast<std::ptrdiff_t>(j));
        }
      }
      const auto at = std::upper_bound(scores.begin(), scores.end(), score, std::greater<>());
      const auto pos = at - scores.begin();
      scores.insert(at, score);
      top.insert(top.begin() + pos, Option{c.point, c.coarse, e.time_s, gain});
      if (static_cast<int>(top.size()) > k) {
        top.pop_back();
        scores.pop_back();
      }
    }
    return top;
  }

  // The value of sending the robots to "first" (one entry per robot; nullopt: it stays) and
  // then following the base policy: the area per second its rounds reveal, counting what the
  // target still needs and the time until it is reached.
  double Simulate(std::vector<Robot> robots, const std::vector<std::optional<Option>>& first,
                  RatedCandidates& rollout) {
    std::vector<uint8_t> open = root_open_;
    double gained = 0.0, time_s = 0.0;  // [cells], [s]
    std::optional<double> reached_s;
    // A round: what each robot reveals, in the order of the round's time (along its path,
    // then at its viewpoint), a cell counted once, at the first robot to see it.
    struct Event {
      double t;  // [s] since the round began
      Point2 at;
      bool path;  // a path point, not the viewpoint
    };
    std::vector<Event> events;
    auto play = [&](const std::vector<std::optional<Option>>& round) {
      double round_s = 0.0;
      events.clear();
      for (size_t r = 0; r < robots.size(); ++r) {
        if (!round[r] || robots[r].coarse < 0) continue;
        const std::vector<float>& field = model_.Field(robots[r].coarse);
        const float cost = field[round[r]->coarse];
        if (cost == kUnreached) continue;
        for (const auto& [q, at_m] : model_.PathPoints(field, round[r]->coarse)) {
          events.push_back({model_.DriveTime(at_m), q, true});
        }
        const double arrival_s = model_.TravelTime(cost);
        events.push_back({arrival_s, round[r]->point, false});
        round_s = std::max(round_s, arrival_s);
        robots[r].coarse = round[r]->coarse;
      }
      std::stable_sort(events.begin(), events.end(),
                       [](const Event& a, const Event& b) { return a.t < b.t; });
      for (const Event& e : events) {
        gained += static_cast<double>(model_.Claim(e.at, e.path, open));
        if (!reached_s && gained >= static_cast<double>(need_)) reached_s = time_s + e.t;
      }
      time_s += round_s;
    };
    play(first);
    for (int round = 0; round < p_.rollout_rounds && !reached_s; ++round) {
      std::vector<std::vector<Option>> options;
      for (const Robot& r : robots) {
        options.push_back(TopOptions(r.coarse, rollout, open, p_.rollout_options));
      }
      play(BaseRound(options, open));
    }
    if (reached_s) return static_cast<double>(need_) / std::max(*reached_s, 1e-6);
    return time_s > 0.0 ? gained / time_s : 0.0;
  }

 private:
  // The base policy's joint round: every combination of the options when at most two robots
  // have some, else one robot at a time in order; the most viewpoint area per round second.
  std::vector<std::optional<Option>> BaseRound(const std::vector<std::vector<Option>>& options,
                                               const std::vector<uint8_t>& open) const {
    std::vector<size_t> movers;
    for (size_t r = 0; r < options.size(); ++r) {
      if (!options[r].empty()) movers.push_back(r);
    }
    std::vector<std::optional<Option>> round(options.size());
    if (movers.size() == 1) round[movers[0]] = options[movers[0]][0];
    if (movers.size() == 2) {
      const std::vector<Option>& a = options[movers[0]];
      const std::vector<Option>& b = options[movers[1]];
      double best = -1.0;
      std::vector<uint8_t> scratch;
      for (const Option& oa : a) {
        scratch = open;
        model_.Claim(oa.point, false, scratch);
        for (const Option& ob : b) {
          if (Distance(oa.point, ob.point) < 1e-9) continue;
          const double score =
              (oa.gain + model_.Gain(ob.point, scratch)) / std::max(oa.time_s, ob.time_s);
          if (score > best) {
            best = score;
            round[movers[0]] = oa;
            round[movers[1]] = ob;
          }
        }
      }
      if (best < 0.0) round[movers[0]] = a[0];
    }
    if (movers.size() > 2) {
      std::vector<uint8_t> scratch = open;
      double round_gain = 0.0, round_s = 0.0;
      for (const size_t r : movers) {
        double best = -1.0;
        for (const Option& o : options[r]) {
          const double gain = model_.Gain(o.point, scratch);
          const double score = (round_gain + gain) / std::max(round_s, o.time_s);
          if (score > best) {
            best = score;
            round[r] = o;
          }
        }
        round_gain += model_.Gain(round[r]->point, scratch);
        round_s = std::max(round_s, round[r]->time_s);
        model_.Claim(round[r]->point, false, scratch);
      }
    }
    return round;
  }

  Model& model_;
  const JointPlannerParams& p_;
  const GridGeometry& g_;
  std::vector<uint8_t> root_open_;
  int64_t need_;
};

}  // namespace

JointPlanner::JointPlanner(JointPlannerParams params) : params_(params) {}

JointPlanner::~JointPlanner() = default;

void JointPlanner::Reset() { model_.reset(); }

std::vector<DecisionRecord> JointPlanner::Plan(const OccupancyGrid& model_grid, bool same_model,
                                               const DecisionContext& context, Deadline deadline,
                                               std::span<const std::vector<Point2>> proposals) {
  // The joint search is one piece of work: a deadline is checked before it, not inside.
  if (deadline.Expired()) return CompleteOutOfTime(context, {});
  const GridGeometry& g = model_grid.geometry();
  assert(context.map.geometry() == g);
  ++decisions_;
  double radius = 0.0;
  std::vector<Point2> positions;
  for (const RobotView& view : context.robots) {
    radius = std::max(radius, view.radius);
    positions.push_back(view.pose.position());
  }
  if (!same_model || !model_ || model_->radius() != radius) {
    model_ = std::make_unique<planner_detail::Model>(model_grid, params_, radius, positions);
  }
  planner_detail::Model& model = *model_;

  // What is left to reveal, and how much of it the target still needs.
  const ExplorableArea& explorable = model.explorable();
  const int64_t n = g.cell_count();
  std::vector<uint8_t> open(static_cast<size_t>(n), 0);
  int64_t unknown = 0;
  for (int64_t i = 0; i < n; ++i) {
    const Cell c = g.CellAt(i);
    open[i] = explorable.Contains(c) && context.map.IsUnknown(c) ? 1 : 0;
    unknown += open[i];
  }
  const int64_t known = explorable.cell_count() - unknown;
  const int64_t need = std::max<int64_t>(
      1, static_cast<int64_t>(
             std::ceil(params_.target_coverage * static_cast<double>(explorable.cell_count()))) -
             known);

  // The decided round's candidates: as the oracle's, cells the robot's own planner may be
  // sent to: known free cells the decision costmap calls traversable, and unknown cells next
  // to known free ones; all of them passable on the model.
  auto known_free = [&](Cell c) { return g.Contains(c) && context.map.IsFree(c); };
  std::vector<Candidate> root_candidates;
  model.ForEachBinCell(
      [&](Cell c) {
        if (!model.model_costmap().IsTraversable(c, false)) return false;
        if (params_.known_targets_only) return IsTargetCell(context.map, context.costmap, c);
        return context.map.IsUnknown(c)
                   ? known_free({c.x - 1, c.y}) || known_free({c.x + 1, c.y}) ||
                         known_free({c.x, c.y - 1}) || known_free({c.x, c.y + 1})
                   : context.map.IsFree(c) && context.costmap.IsTraversable(c, false);
      },
      [&](Cell c) {
        const Point2 p = g.CenterOf(c);
        if (!NearFailedTarget(context, p)) root_candidates.push_back({p, model.CoarseOf(c)});
      });

  Search search(model, params_, std::move(open), need, g);
  const BoxCounts counts(g, search.root_open());
  RatedCandidates root = search.Rate(root_candidates, counts);
  RatedCandidates rollout = search.Rate(model.all_bins(), counts);

  // The asking robots' options are rated on what the robots driving to a target leave.
  std::vector<uint8_t> scoring_open = search.root_open();
  for (const RobotView& view : context.robots) {
    if (!view.needs_goal && view.goal) model.Claim(*view.goal, false, scoring_open);
  }
  std::vector<uint8_t> sequential_open = scoring_open;
  std::vector<Search::Robot> robots;
  std::vector<size_t> asking;
  std::vector<std::vector<Option>> options;
  for (const RobotView& view : context.robots) {
    Search::Robot r;
    r.coarse = model.CoarseNear(view.pose.position());
    r.asking = view.needs_goal;
    if (!view.needs_goal && view.goal) {
      const int goal = model.CoarseNear(*view.goal);
      if (goal >= 0 && r.coarse >= 0) {
        const float cost = model.Field(r.coarse)[goal];
        if (cost != kUnreached) {
          r.in_progress = Option{*view.goal, goal, model.TravelTime(cost), 0.0};
        }
      }
    }
    if (view.needs_goal) {
      // Its best options on its own, and first its best after the earlier asking robots'
      // greedy choices (the oracle's rule), so that the oracle's assignment is among them.
      const size_t a = asking.size();
      asking.push_back(robots.size());
      std::vector<Option> mine;
      auto add = [&](const Option& o) {
        const bool known = std::any_of(mine.begin(), mine.end(), [&](const Option& m) {
          return Distance(m.point, o.point) < 1e-9;
        });
        if (!known) mine.push_back(o);
      };
      // The caller's proposals first, as options rated on the model.
      if (a < proposals.size() && r.coarse >= 0) {
        const std::vector<float>& field = model.Field(r.coarse);
        for (const Point2 p : proposals[a]) {
          const std::optional<Cell> c = g.CellOf(p);
          if (!c) continue;
          const int coarse = model.CoarseOf(*c);
          if (field[coarse] == kUnreached) continue;
          add(Option{p, coarse, model.TravelTime(field[coarse]), model.Gain(p, scoring_open)});
        }
      }
      if (a >= proposals.size() || mine.empty() || params_.proposals_and_own_options) {
        std::vector<Option> greedy = search.TopOptions(r.coarse, root, sequential_open,
                                                       std::max(1, params_.root_options / 2));
        if (!greedy.empty()) model.Claim(greedy[0].point, false, sequential_open);
        for (const Option& o : greedy) add(o);
        for (const Option& o :
             search.TopOptions(r.coarse, root, scoring_open, std::max(1, params_.root_options))) {
          add(o);
        }
      }
      options.push_back(std::move(mine));
    }
    robots.push_back(r);
  }

  // The joint assignments of the asking robots' options, each simulated.
  std::vector<std::optional<Option>> first(robots.size());
  for (size_t r = 0; r < robots.size(); ++r) first[r] = robots[r].in_progress;
  std::vector<std::optional<Option>> best = first;
  for (size_t a = 0; a < asking.size(); ++a) {
    if (!options[a].empty()) best[asking[a]] = options[a][0];
  }
  auto simulate = [&](const std::vector<std::optional<Option>>& assignment) {
    ++assignments_simulated_;
    return search.Simulate(robots, assignment, rollout);
  };
  const bool within_search_limit =
      params_.max_search_robots == 0 ||
      static_cast<int>(context.robots.size()) <= params_.max_search_robots;
  auto same = [](const std::optional<Option>& x, const std::optional<Option>& y) {
    return x && y && Distance(x->point, y->point) < 1e-9;
  };
  if (!within_search_limit) {
    // A large fleet: each robot's first option, its best after the earlier robots' choices.
  } else if (asking.size() == 1 && options[0].size() > 1) {
    double best_value = -1.0;
    for (const Option& o : options[0]) {
      std::vector<std::optional<Option>> assignment = first;
      assignment[asking[0]] = o;
      const double value = simulate(assignment);
      if (value > best_value) {
        best_value = value;
        best = assignment;
      }
    }
  } else if (asking.size() == 2 && (options[0].size() > 1 || options[1].size() > 1)) {
    double best_value = -1.0;
    std::vector<std::optional<Option>> as, bs;
    for (const Option& o : options[0]) as.push_back(o);
    for (const Option& o : options[1]) bs.push_back(o);
    if (as.empty()) as.push_back(std::nullopt);
    if (bs.empty()) bs.push_back(std::nullopt);
    for (const auto& oa : as) {
      for (const auto& ob : bs) {
        if (same(oa, ob)) continue;
        std::vector<std::optional<Option>> assignment = first;
        assignment[asking[0]] = oa;
        assignment[asking[1]] = ob;
        const double value = simulate(assignment);
        if (value > best_value) {
          best_value = value;
          best = assignment;
        }
      }
    }
  } else if (asking.size() > 2 && (params_.max_search_robots == 0 ||
                                   static_cast<int>(asking.size()) <= params_.max_search_robots)) {
    // One robot at a time, the others held at their best so far.
    double best_value = simulate(best);
    for (size_t a = 0; a < asking.size(); ++a) {
      for (const Option& o : options[a]) {
        std::vector<std::optional<Option>> assignment = best;
        assignment[asking[a]] = o;
        bool clash = false;
        for (size_t b = 0; b < asking.size(); ++b) {
          clash = clash || (b != a && same(assignment[asking[b]], assignment[asking[a]]));
        }
        if (clash) continue;
        const double value = simulate(assignment);
        if (value > best_value) {
          best_value = value;
          best = assignment;
        }
      }
    }
  }

  std::vector<DecisionRecord> decisions;
  for (const size_t r : asking) {
    decisions.push_back(RecordFor(context.robots[r],
                                  best[r] ? std::optional<Point2>(best[r]->point) : std::nullopt));
  }
  return decisions;
}

OccupancyGrid OptimisticModel(const OccupancyGrid& map) {
  OccupancyGrid model(map.geometry(), kFree);
  std::vector<int8_t>& out = model.mutable_data();
  const std::vector<int8_t>& in = map.data();
  for (size_t i = 0; i < in.size(); ++i) {
    if (in[i] >= OccupancyGrid::kObstacleThreshold) out[i] = kOccupied;
    if (in[i] < 0) out[i] = kModelUnknown;
  }
  return model;
}

JointPlannerParams JointStrategy::DefaultParams() {
  JointPlannerParams p;
  p.rollout_rounds = 0;
  p.known_targets_only = true;
  p.max_search_robots = kJointMaxSearchRobots;
  return p;
}

OccupancyGrid ModelOf(const OccupancyGrid& map, double wall_threshold,
                      std::shared_ptr<const WallPredictor>& predictor) {
  if (!(wall_threshold > 0.0)) return OptimisticModel(map);
  if (!predictor) predictor = ShippedWallPredictor();
  return PredictedWallsModel(map, *predictor, wall_threshold);
}

JointStrategy::JointStrategy(JointPlannerParams params) : params_(params), planner_(params) {}

void JointStrategy::Reset(uint64_t /*seed*/) { planner_.Reset(); }

std::vector<DecisionRecord> JointStrategy::Decide(const DecisionContext& context,
                                                  Deadline deadline) {
  if (deadline.Expired()) return CompleteOutOfTime(context, {});
  model_ = ModelOf(context.map, params_.wall_threshold, walls_);
  std::vector<DecisionRecord> decisions =
      planner_.Plan(model_, /*same_model=*/false, context, deadline);
  // Predicted walls may close every frontier a robot could reach: never let a guess end the
  // exploration; such a round is planned on the optimistic model instead.
  if (params_.wall_threshold > 0.0 && !deadline.Expired() &&
      std::any_of(decisions.begin(), decisions.end(),
                  [](const DecisionRecord& d) { return !d.target && !d.out_of_time; })) {
    model_ = OptimisticModel(context.map);
    decisions = planner_.Plan(model_, /*same_model=*/false, context, deadline);
  }
  return decisions;
}

}  // namespace vorex
