#include "sim/oracle_strategy.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "core/astar.h"
#include "core/box_counts.h"
#include "policy/exploration_snapshot.h"

namespace vorex {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The traversable cell of "costmap" nearest to "p" [m] within "radius" [m]; nullopt when none.
std::optional<Cell> NearestTraversable(const Costmap& costmap, Point2 p, double radius) {
  const GridGeometry& g = costmap.geometry();
  if (const auto own = g.CellOf(p); own && costmap.IsTraversable(*own, false)) return own;
  const int r = g.CeilCells(radius);
  const Cell centre = g.UnboundedCellOf(p);
  std::optional<Cell> best;
  double best_d = kInfinity;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const Cell c{centre.x + dx, centre.y + dy};
      if (!costmap.IsTraversable(c, false)) continue;
      const double d = Distance(g.CenterOf(c), p);
      if (d <= radius && d < best_d) {
        best = c;
        best_d = d;
      }
    }
  }
  return best;
}

struct Candidate {
  Cell cell;
  Point2 point;  // [m], the centre of "cell"
};

}  // namespace

OracleStrategy::OracleStrategy(const World& world, OracleStrategyParams params)
    : world_(&world), params_(params) {}

void OracleStrategy::InflateTruthFor(double radius) {
  if (radius == inflated_for_) return;
  InflationParams inflation;
  inflation.robot_radius = radius + params_.safety_margin;
  truth_costmap_ = InflateObstacles(world_->truth(), inflation);
  inflated_for_ = radius;
}

double OracleStrategy::TravelTime(double path_m) const {
  const double v = params_.max_speed, a = params_.acceleration;
  // Accelerate to v and brake again; a short trip never reaches v.
  const double t = path_m >= v * v / a ? path_m / v + v / a : 2.0 * std::sqrt(path_m / a);
  return t + params_.goal_overhead_s;
}

double OracleStrategy::Gain(Point2 from, const std::vector<uint8_t>& open) const {
  const GridGeometry& g = world_->geometry();
  const double dr = g.resolution();
  const double dtheta = 2.0 * std::numbers::pi / params_.gain_rays;
  double area = 0.0;
  for (int k = 0; k < params_.gain_rays; ++k) {
    const double angle = k * dtheta;
    const Point2 dir{std::cos(angle), std::sin(angle)};
    for (double r = 0.5 * dr; r < params_.sensor_range; r += dr) {
      const auto cell = g.CellOf(from + r * dir);
      if (!cell || world_->IsObstacle(*cell)) break;
      if (open[g.IndexOf(*cell)]) area += dtheta * r * dr;
    }
  }
  return area;
}

void OracleStrategy::Claim(Point2 from, std::vector<uint8_t>& open) const {
  const GridGeometry& g = world_->geometry();
  const double dr = g.LengthOf(0.5);
  for (int k = 0; k < params_.claim_rays; ++k) {
    const double angle = k * 2.0 * std::numbers::pi / params_.claim_rays;
    const Point2 dir{std::cos(angle), std::sin(angle)};
    for (double r = 0.0; r < params_.sensor_range; r += dr) {
      const auto cell = g.CellOf(from + r * dir);
      if (!cell || world_->IsObstacle(*cell)) break;
      open[g.IndexOf(*cell)] = 0;
    }
  }
}

std::vector<DecisionRecord> OracleStrategy::Decide(const DecisionContext& context,
                                                   Deadline deadline) {
  const GridGeometry& g = world_->geometry();
  assert(context.map.geometry() == g);
  double radius = 0.0;
  for (const RobotView& view : context.robots) radius = std::max(radius, view.radius);
  InflateTruthFor(radius);

  // What is left to reveal: truly free cells the merged map does not know yet, less what the
  // robots already driving to a target will see from it.
  const int64_t n = g.cell_count();
  std::vector<uint8_t> open(static_cast<size_t>(n), 0);
  for (int64_t i = 0; i < n; ++i) {
    const Cell c = g.CellAt(i);
    open[i] = context.map.IsUnknown(c) && !world_->IsObstacle(c) ? 1 : 0;
  }
  for (const RobotView& view : context.robots) {
    if (!view.needs_goal && view.goal) Claim(*view.goal, open);
  }

  // Candidates: per bin of "spacing" cells, the eligible cell nearest the bin's centre.
  const int spacing = std::max(1, g.RoundCells(params_.candidate_spacing));
  const int bins_x = (g.width() + spacing - 1) / spacing;
  const int bins_y = (g.height() + spacing - 1) / spacing;
  std::vector<int64_t> best_in_bin(static_cast<size_t>(bins_x) * bins_y, -1);
  std::vector<int> best_d2(best_in_bin.size(), std::numeric_limits<int>::max());
  auto known_free = [&](Cell c) { return g.Contains(c) && context.map.IsFree(c); };
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const Cell c{x, y};
      if (!truth_costmap_.IsTraversable(c, false)) continue;
      const bool eligible = context.map.IsUnknown(c)
                                ? known_free({x - 1, y}) || known_free({x + 1, y}) ||
                                      known_free({x, y - 1}) || known_free({x, y + 1})
                                : context.map.IsFree(c) && context.costmap.IsTraversable(c, false);
      if (!eligible) continue;
      const int bx = x / spacing, by = y / spacing;
      const int dx = 2 * (x - bx * spacing) - (spacing - 1);
      const int dy = 2 * (y - by * spacing) - (spacing - 1);
      const size_t bin = static_cast<size_t>(by) * bins_x + bx;
      if (dx * dx + dy * dy < best_d2[bin]) {
        best_d2[bin] = dx * dx + dy * dy;
        best_in_bin[bin] = g.IndexOf(c);
      }
    }
  }
  std::vector<Candidate> candidates;
  for (const int64_t index : best_in_bin) {
    if (index < 0) continue;
    const Cell c = g.CellAt(index);
    const Point2 p = g.CenterOf(c);
    if (NearFailedTarget(context, p)) continue;
    candidates.push_back({c, p});
  }

  const double cell_area = g.AreaOf(1);
  const int range_cells = g.CeilCells(params_.sensor_range);
  std::vector<DecisionRecord> decisions;
  for (const RobotView& view : context.robots) {
    if (!view.needs_goal) continue;
    if (deadline.Expired()) return CompleteOutOfTime(context, std::move(decisions));
    DecisionRecord decision = RecordFor(view, std::nullopt);
    const Point2 position = view.pose.position();
    const std::optional<Cell> start = NearestTraversable(truth_costmap_, position, 0.5);
    if (start) {
      PlanOptions plan;
      plan.allow_unknown = false;
      const DistanceField field = ComputeDistanceField(truth_costmap_, *start, plan);
      const BoxCounts counts(g, open);
      // Each reachable candidate with its time and a bound on its score (every open cell in
      // the square around it seen), best bound first.
      struct Option {
        size_t candidate;
        double time_s;
        double bound;
      };
      std::vector<Option> options;
      for (size_t i = 0; i < candidates.size(); ++i) {
        const Candidate& c = candidates[i];
        const float cost = field.At(c.cell);
        if (!std::isfinite(cost) || Distance(c.point, position) < params_.min_goal_distance) {
          continue;
        }
        const CellBox box{c.cell.x - range_cells, c.cell.y - range_cells,
                          c.cell.x + range_cells + 1, c.cell.y + range_cells + 1};
        const double upper = static_cast<double>(counts.Count(box)) * cell_area;
        if (upper < params_.min_gain) continue;
        const double time_s = TravelTime(cost);
        options.push_back({i, time_s, upper / time_s});
      }
      std::sort(options.begin(), options.end(), [](const Option& a, const Option& b) {
        return a.bound != b.bound ? a.bound > b.bound : a.candidate < b.candidate;
      });
      double best_score = 0.0;
      for (const Option& o : options) {
        if (o.bound <= best_score) break;
        if (deadline.Expired()) {  // the best candidate so far
          decision.out_of_time = true;
          break;
        }
        const double gain = Gain(candidates[o.candidate].point, open);
        if (gain < params_.min_gain) continue;
        const double score = gain / o.time_s;
        if (score > best_score) {
          best_score = score;
          decision.target = candidates[o.candidate].point;
        }
      }
    }
    if (decision.target) {
      decision.no_target = NoTargetReason::kNone;
      Claim(*decision.target, open);
    } else if (decision.out_of_time) {
      decision.no_target = NoTargetReason::kOutOfTime;
    }
    decisions.push_back(decision);
  }
  return decisions;
}

}  // namespace vorex
