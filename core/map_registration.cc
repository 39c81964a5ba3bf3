#include "core/map_registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <queue>
#include <utility>
#include <vector>

namespace vorex {
namespace {

// A likelihood field over a grid of "width" x "height" cells: exp(-d^2 / (2 sigma^2)) with d
// the distance [cells] to the nearest obstacle cell, zero beyond 3 sigma.
struct Field {
  int width = 0, height = 0;
  std::vector<float> value;
  float At(int x, int y) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return 0.0f;
    return value[static_cast<size_t>(y) * width + x];
  }
};

// "obstacle" (row-major, "width" x "height"), its likelihood field with "sigma" [cells], and the
// distance [cells] to the nearest obstacle (when "distance" is not null).
Field LikelihoodField(const std::vector<uint8_t>& obstacle, int width, int height, double sigma,
                      std::vector<float>* distance = nullptr) {
  Field field{width, height, std::vector<float>(obstacle.size(), 0.0f)};
  cv::Mat free(height, width, CV_8U);
  bool any = false;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool o = obstacle[static_cast<size_t>(y) * width + x] != 0;
      free.at<uint8_t>(y, x) = o ? 0 : 255;
      any = any || o;
    }
  }
  if (!any) {
    if (distance) distance->assign(obstacle.size(), 1e9f);
    return field;
  }
  cv::Mat d;
  cv::distanceTransform(free, d, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  if (distance) distance->resize(obstacle.size());
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float dist = d.at<float>(y, x);
      const size_t i = static_cast<size_t>(y) * width + x;
      if (distance) (*distance)[i] = dist;
      const double r = dist / sigma;
      field.value[i] = r > 3.0 ? 0.0f : static_cast<float>(std::exp(-0.5 * r * r));
    }
  }
  return field;
}

// The max of "field" over [x, x + 2^h) x [y, y + 2^h), for every (x, y) with x in
// [-pad, width), y in [-pad, height), pad = 2^levels - 1: one grid per level h.
class MaxGrids {
 public:
  MaxGrids(const Field& field, int levels) : pad_((1 << levels) - 1), grids_(std::move(Pool())) {
    w_ = field.width + pad_;
    h_ = field.height + pad_;
    grids_.resize(static_cast<size_t>(levels) + 1);
    std::vector<float>& g0 = grids_[0];
    g0.assign(static_cast<size_t>(w_) * h_, 0.0f);
    for (int y = 0; y < field.height; ++y) {
      for (int x = 0; x < field.width; ++x) g0[Index(x, y)] = field.At(x, y);
    }
    for (int level = 1; level <= levels; ++level) {
      const int half = 1 << (level - 1);
      const std::vector<float>& prev = grids_[static_cast<size_t>(level) - 1];
      std::vector<float>& g = grids_[static_cast<size_t>(level)];
      g.resize(prev.size());  // every cell is written below
      for (int y = -pad_; y < field.height; ++y) {
        for (int x = -pad_; x < field.width; ++x) {
          g[Index(x, y)] =
              std::max(std::max(Get(prev, x, y), Get(prev, x + half, y)),
                       std::max(Get(prev, x, y + half), Get(prev, x + half, y + half)));
        }
      }
    }
  }
  // The buffers go back to this thread's pool: a registration runs often, on grids of megabytes,
  // and fresh pages would cost more than the search.
  ~MaxGrids() { Pool() = std::move(grids_); }
  MaxGrids(const MaxGrids&) = delete;
  MaxGrids& operator=(const MaxGrids&) = delete;
  float At(int level, int x, int y) const { return Get(grids_[static_cast<size_t>(level)], x, y); }
  // The row-major layout, for sums over many cells: level "level"'s value at (x, y) is
  // Data(level)[Index(x, y)] for x in [-pad, width), y in [-pad, height).
  const float* Data(int level) const { return grids_[static_cast<size_t>(level)].data(); }
  int pad() const { return pad_; }
  int stride() const { return w_; }
  int rows() const { return h_; }
  size_t Index(int x, int y) const { return static_cast<size_t>(y + pad_) * w_ + (x + pad_); }

 private:
  static std::vector<std::vector<float>>& Pool() {
    thread_local std::vector<std::vector<float>> pool;
    return pool;
  }
  float Get(const std::vector<float>& g, int x, int y) const {
    if (x < -pad_ || y < -pad_ || x >= w_ - pad_ || y >= h_ - pad_) return 0.0f;
    return g[Index(x, y)];
  }
  int pad_, w_, h_;
  std::vector<std::vector<float>> grids_;
};

struct Node {
  float bound;
  int angle, x, y, level;
  bool operator<(const Node& o) const {
    if (bound != o.bound) return bound < o.bound;
    // Ties broken the same way every time.
    if (level != o.level) return level > o.level;
    if (angle != o.angle) return angle > o.angle;
    if (x != o.x) return x > o.x;
    return y > o.y;
  }
};

struct SearchHit {
  bool found = false;
  Node node{};
  bool exhausted = false;  // the node budget ran out
  float remaining = 0.0f;  // then: the highest bound still open
};

// Best-first branch and bound over angles and translations of the search grid. "offsets"
// [angle][point] are the points' cells relative to the translation cell. Leaves (level 0) for
// which "excluded" holds are skipped, and nodes for which "inside" holds (every translation of
// them excluded) are not expanded; nodes whose bound is at most "floor" are dropped.
template <typename Excluded, typename Inside>
SearchHit Search(const MaxGrids& grids, int levels, int width, int height,
                 const std::vector<std::vector<std::pair<int, int>>>& offsets, float floor,
                 int64_t max_nodes, int64_t& nodes, Excluded excluded, Inside inside) {
  const int n_angles = static_cast<int>(offsets.size());
  const float inv = 1.0f / static_cast<float>(offsets[0].size());
  // Per angle the points' offsets in the grids' row-major layout and their extent: a node whose
  // points all fall inside the grids sums by index, the others cell by cell (outside is 0). The
  // same values in the same order: the same sums.
  struct Linear {
    std::vector<ptrdiff_t> index;
    int min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  };
  std::vector<Linear> linear(offsets.size());
  for (size_t a = 0; a < offsets.size(); ++a) {
    Linear& l = linear[a];
    l.index.reserve(offsets[a].size());
    for (const auto& [ox, oy] : offsets[a]) {
      l.index.push_back(static_cast<ptrdiff_t>(oy) * grids.stride() + ox);
      l.min_x = std::min(l.min_x, ox);
      l.max_x = std::max(l.max_x, ox);
      l.min_y = std::min(l.min_y, oy);
      l.max_y = std::max(l.max_y, oy);
    }
  }
  const int pad = grids.pad(), right = grids.stride() - pad, end_y = grids.rows() - pad;
  const auto bound = [&](int a, int x, int y, int level) {
    const Linear& l = linear[static_cast<size_t>(a)];
    float sum = 0.0f;
    if (x + l.min_x >= -pad && y + l.min_y >= -pad && x + l.max_x < right && y + l.max_y < end_y) {
      const float* g = grids.Data(level) + grids.Index(x, y);
      for (const ptrdiff_t i : l.index) sum += g[i];
      return sum * inv;
    }
    for (const auto& [ox, oy] : offsets[static_cast<size_t>(a)]) {
      sum += grids.At(level, x + ox, y + oy);
    }
    return sum * inv;
  };
  std::priority_queue<Node> open;
  const int top = 1 << levels;
  for (int a = 0; a < n_angles; ++a) {
    for (int y = 0; y < height; y += top) {
      for (int x = 0; x < width; x += top) {
        const float b = bound(a, x, y, levels);
        if (b > floor) open.push({b, a, x, y, levels});
      }
    }
  }
  SearchHit hit;
  int64_t taken = 0;
  while (!open.empty()) {
    if (taken >= max_nodes) {
      hit.exhausted = true;
      hit.remaining = open.top().bound;
      return hit;
    }
    const Node node = open.top();
    open.pop();
    ++taken;
    ++nodes;
    if (node.level == 0) {
      if (excluded(node)) continue;
      hit.found = true;
      hit.node = node;
      return hit;
    }
    if (inside(node)) continue;
    const int half = 1 << (node.level - 1);
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        const int x = node.x + dx * half, y = node.y + dy * half;
        if (x >= width || y >= height) continue;
        const float b = bound(node.angle, x, y, node.level - 1);
        if (b > floor) open.push({b, node.angle, x, y, node.level - 1});
      }
    }
  }
  return hit;
}

double AngleDistance(double a, double b) { return std::abs(NormalizeAngle(a - b)); }

}  // namespace

// The reference's obstacles at its own resolution: their likelihood field (sigma 1.5 cells)
// and the distance [cells] to the nearest.
struct FineReference {
  Field field;
  std::vector<float> distance;
};

FineReference MakeFineReference(const OccupancyGrid& reference) {
  const GridGeometry& rg = reference.geometry();
  std::vector<uint8_t> obstacle(static_cast<size_t>(rg.cell_count()), 0);
  for (int y = 0; y < rg.height(); ++y) {
    for (int x = 0; x < rg.width(); ++x) {
      if (reference.IsObstacle({x, y})) obstacle[static_cast<size_t>(y) * rg.width() + x] = 1;
    }
  }
  FineReference fine;
  fine.field = LikelihoodField(obstacle, rg.width(), rg.height(), 1.5, &fine.distance);
  return fine;
}

// A pose of the local map's points (relative to their centroid): rotation "angle", centroid
// at "t" in the reference, and its mean match "score".
struct FinePose {
  double angle = 0.0;
  Point2 t;
  double score = 0.0;
};

// Hill-climbs "start" over a grid of rotations within "angle_span" [rad] and translations
// within "translation_span" [m], three passes each half as wide, at the reference's resolution.
FinePose RefineAround(const GridGeometry& rg, const Field& fine, const std::vector<Point2>& points,
                      FinePose start, double angle_span, double translation_span, double r_max) {
  const auto score_of = [&](double angle, Point2 t) {
    const double c = std::cos(angle), s = std::sin(angle);
    double sum = 0.0;
    for (const Point2& p : points) {
      const Cell cell = rg.UnboundedCellOf({t.x + c * p.x - s * p.y, t.y + s * p.x + c * p.y});
      sum += fine.At(cell.x, cell.y);
    }
    return points.empty() ? 0.0 : sum / static_cast<double>(points.size());
  };
  const double fine_step = rg.resolution() / r_max;
  FinePose best = start;
  best.score = score_of(best.angle, best.t);
  for (double span = 1.0; span >= 0.25; span *= 0.5) {
    const int na = std::max(1, static_cast<int>(std::ceil(span * angle_span / fine_step)));
    const int nt =
        std::max(1, static_cast<int>(std::ceil(span * translation_span / rg.resolution())));
    const FinePose centre = best;
    const double da = span * angle_span / na, dt = span * translation_span / nt;
    for (int i = -na; i <= na; ++i) {
      for (int j = -nt; j <= nt; ++j) {
        for (int k = -nt; k <= nt; ++k) {
          const double a = centre.angle + i * da;
          const Point2 tt{centre.t.x + j * dt, centre.t.y + k * dt};
          const double sc = score_of(a, tt);
          if (sc > best.score) best = {a, tt, sc};
        }
      }
    }
  }
  return best;
}

// The local map's obstacle cells' centres, at most "cap" of them evenly spread.
std::vector<Point2> ObstaclePoints(const OccupancyGrid& local, size_t cap) {
  const GridGeometry& lg = local.geometry();
  std::vector<Point2> all;
  for (int y = 0; y < lg.height(); ++y) {
    for (int x = 0; x < lg.width(); ++x) {
      if (local.IsObstacle({x, y})) all.push_back(lg.CenterOf({x, y}));
    }
  }
  if (all.size() <= cap) return all;
  std::vector<Point2> kept;
  const double stride = static_cast<double>(all.size()) / cap;
  for (double k = 0; k < static_cast<double>(all.size()); k += stride) {
    kept.push_back(all[static_cast<size_t>(k)]);
  }
  return kept;
}

// Counts the cells known in both maps with "local" laid on "reference" by "transform", and the
// ones that conflict: a free local cell on a reference obstacle, or a local obstacle on
// reference free space more than 2 cells from any obstacle.
void CountAgreement(const OccupancyGrid& reference, const std::vector<float>& distance,
                    const OccupancyGrid& local, const Pose2& transform, RegistrationResult& out) {
  const GridGeometry& rg = reference.geometry();
  const GridGeometry& lg = local.geometry();
  int64_t overlap = 0, conflicts = 0;
  for (int y = 0; y < lg.height(); ++y) {
    for (int x = 0; x < lg.width(); ++x) {
      const int8_t v = local.At({x, y});
      if (v < 0) continue;
      const Cell c = rg.UnboundedCellOf(Apply(transform, lg.CenterOf({x, y})));
      if (!rg.Contains(c) || reference.IsUnknown(c)) continue;
      ++overlap;
      const bool local_obstacle = v >= OccupancyGrid::kObstacleThreshold;
      if (!local_obstacle && reference.IsObstacle(c)) {
        ++conflicts;
      } else if (local_obstacle && distance[static_cast<size_t>(c.y) * rg.width() + c.x] > 2.0f) {
        ++conflicts;
      }
    }
  }
  out.overlap_cells = overlap;
  out.agreement = overlap > 0 ? 1.0 - static_cast<double>(conflicts) / overlap : 0.0;
}

// Fills in "accepted" or, naming the first check that failed, "reason" (RegistrationParams).
void Decide(const RegistrationParams& params, bool check_ambiguity, RegistrationResult& result) {
  char why[256];
  if (result.score < params.min_score) {
    std::snprintf(why, sizeof why, "weak match: score %.3f below %.3f", result.score,
                  params.min_score);
  } else if (check_ambiguity &&
             result.second_score > params.max_second_ratio * result.best_search_score) {
    std::snprintf(
        why, sizeof why,
        "ambiguous: a distinct pose scores %.3f against the best's %.3f (ratio %.2f above "
        "%.2f)",
        result.second_score, result.best_search_score,
        result.second_score / result.best_search_score, params.max_second_ratio);
  } else if (result.overlap_cells < params.min_overlap_cells) {
    std::snprintf(why, sizeof why, "too little overlap: %lld cells known in both, fewer than %lld",
                  static_cast<long long>(result.overlap_cells),
                  static_cast<long long>(params.min_overlap_cells));
  } else if (result.agreement < params.min_agreement) {
    std::snprintf(why, sizeof why,
                  "the maps disagree: %.1f %% of the overlap agrees, below %.1f %%",
                  100.0 * result.agreement, 100.0 * params.min_agreement);
  } else {
    result.accepted = true;
    return;
  }
  result.reason = why;
}

// The transform of a local map whose points, relative to "centroid", are rotated by "angle" with
// the centroid at "t".
Pose2 TransformOf(double angle, Point2 t, Point2 centroid) {
  return {t.x - (std::cos(angle) * centroid.x - std::sin(angle) * centroid.y),
          t.y - (std::sin(angle) * centroid.x + std::cos(angle) * centroid.y),
          NormalizeAngle(angle)};
}

RegistrationResult RegisterMaps(const OccupancyGrid& reference, const OccupancyGrid& local,
                                const RegistrationParams& params) {
  RegistrationResult result;
  const GridGeometry& rg = reference.geometry();
  const GridGeometry& lg = local.geometry();
  const int factor =
      std::max(1, static_cast<int>(std::lround(params.search_resolution / rg.resolution())));
  const double res = factor * rg.resolution();  // [m] of a search cell
  const int cw = (rg.width() + factor - 1) / factor, ch = (rg.height() + factor - 1) / factor;

  // The robot map's obstacle cells, one per search cell, about their centroid.
  std::map<std::pair<int64_t, int64_t>, Point2> pooled;
  std::vector<Point2> fine_points;
  for (int y = 0; y < lg.height(); ++y) {
    for (int x = 0; x < lg.width(); ++x) {
      if (!local.IsObstacle({x, y})) continue;
      const Point2 p = lg.CenterOf({x, y});
      fine_points.push_back(p);
      const std::pair<int64_t, int64_t> key{static_cast<int64_t>(std::floor(p.x / res)),
                                            static_cast<int64_t>(std::floor(p.y / res))};
      pooled.emplace(key, Point2{(key.first + 0.5) * res, (key.second + 0.5) * res});
    }
  }
  std::vector<Point2> points;
  for (const auto& [key, p] : pooled) points.push_back(p);
  if (static_cast<int>(points.size()) < params.min_points) {
    result.reason = "too little seen: " + std::to_string(points.size()) +
                    " obstacle cells of the robot's map at the search resolution, fewer than " +
                    std::to_string(params.min_points);
    return result;
  }
  if (static_cast<int>(points.size()) > params.max_points) {
    std::vector<Point2> kept;
    const double stride = static_cast<double>(points.size()) / params.max_points;
    for (int k = 0; k < params.max_points; ++k) {
      kept.push_back(points[static_cast<size_t>(k * stride)]);
    }
    points = std::move(kept);
  }
  result.points = static_cast<int>(points.size());
  Point2 centroid{0.0, 0.0};
  for (const Point2& p : points) centroid = centroid + p;
  centroid = (1.0 / static_cast<double>(points.size())) * centroid;
  double r_max = res;
  for (Point2& p : points) {
    p = p - centroid;
    r_max = std::max(r_max, Norm(p));
  }

  // The reference's obstacles pooled to the search grid, and their likelihood field.
  std::vector<uint8_t> coarse(static_cast<size_t>(cw) * ch, 0);
  for (int y = 0; y < rg.height(); ++y) {
    for (int x = 0; x < rg.width(); ++x) {
      if (reference.IsObstacle({x, y})) {
        coarse[static_cast<size_t>(y / factor) * cw + x / factor] = 1;
      }
    }
  }
  const Field field = LikelihoodField(coarse, cw, ch, 1.0);
  int levels = 3;
  while (levels < 10 && (1 << levels) * 4 < std::max(cw, ch)) ++levels;
  const MaxGrids grids(field, levels);

  // Every rotation, in steps that move the farthest point by about one search cell.
  const int n_angles =
      std::max(8, static_cast<int>(std::ceil(2.0 * std::numbers::pi / (res / r_max))));
  const double step = 2.0 * std::numbers::pi / n_angles;
  std::vector<std::vector<std::pair<int, int>>> offsets(static_cast<size_t>(n_angles));
  for (int a = 0; a < n_angles; ++a) {
    const double c = std::cos(a * step), s = std::sin(a * step);
    auto& o = offsets[static_cast<size_t>(a)];
    o.reserve(points.size());
    for (const Point2& p : points) {
      o.emplace_back(static_cast<int>(std::lround((c * p.x - s * p.y) / res)),
                     static_cast<int>(std::lround((s * p.x + c * p.y) / res)));
    }
  }
  // Translation cell (x, y) puts the centroid at the centre of search cell (x, y).
  const auto centre = [&](int x, int y) {
    return Point2{rg.origin().x + (x + 0.5) * res, rg.origin().y + (y + 0.5) * res};
  };

  const SearchHit best = Search(
      grids, levels, cw, ch, offsets, static_cast<float>(params.min_score) * 0.5f, params.max_nodes,
      result.nodes, [](const Node&) { return false; }, [](const Node&) { return false; });
  if (best.exhausted) {
    result.reason =
        "search too large: " + std::to_string(params.max_nodes) + " nodes without a best pose";
    return result;
  }
  if (!best.found) {
    result.reason = "no match: no pose scores above " + std::to_string(params.min_score * 0.5);
    return result;
  }
  const double best_angle = best.node.angle * step;
  const Point2 best_centre = centre(best.node.x, best.node.y);
  result.best_search_score = best.node.bound;
  result.transform = TransformOf(best_angle, best_centre, centroid);

  // Refined at the reference's resolution around the best pose.
  const FineReference fine = MakeFineReference(reference);
  std::vector<Point2> refine_points;
  {
    const size_t cap = static_cast<size_t>(params.max_points) * 2;
    const double stride =
        fine_points.size() > cap ? static_cast<double>(fine_points.size()) / cap : 1.0;
    for (double k = 0; k < static_cast<double>(fine_points.size()); k += stride) {
      refine_points.push_back(fine_points[static_cast<size_t>(k)] - centroid);
    }
  }
  const FinePose refined =
      RefineAround(rg, fine.field, refine_points, {best_angle, best_centre, 0.0}, step, res, r_max);
  const double angle = refined.angle;
  const Point2 t = refined.t;
  result.score = refined.score;
  result.transform = TransformOf(angle, t, centroid);

  // The best distinct hypothesis, if any scores above the ratio of the best.
  const double dt_cells = params.distinct_translation / res;
  const auto near_best = [&](int a, double x, double y) {
    return AngleDistance(a * step, best_angle) <= params.distinct_rotation &&
           std::hypot(x - best.node.x, y - best.node.y) <= dt_cells;
  };
  const float floor = static_cast<float>(params.max_second_ratio) * best.node.bound;
  const SearchHit second = Search(
      grids, levels, cw, ch, offsets, floor, params.max_nodes, result.nodes,
      [&](const Node& n) { return near_best(n.angle, n.x, n.y); },
      [&](const Node& n) {
        const double size = (1 << n.level) - 1;
        return near_best(n.angle, n.x, n.y) && near_best(n.angle, n.x + size, n.y) &&
               near_best(n.angle, n.x, n.y + size) && near_best(n.angle, n.x + size, n.y + size);
      });
  result.second_score = second.exhausted ? second.remaining
                        : second.found   ? second.node.bound
                                         : 0.0;

  // Agreement of the cells known in both maps at the refined pose.
  CountAgreement(reference, fine.distance, local, result.transform, result);

  Decide(params, /*check_ambiguity=*/true, result);
  return result;
}

RegistrationResult RefineRegistration(const OccupancyGrid& reference, const OccupancyGrid& local,
                                      const Pose2& initial, const RegistrationParams& params,
                                      double translation_window, double rotation_window) {
  RegistrationResult result;
  result.transform = initial;
  const GridGeometry& rg = reference.geometry();
  std::vector<Point2> points =
      ObstaclePoints(local, static_cast<size_t>(std::max(1, params.max_points)) * 2);
  result.points = static_cast<int>(points.size());
  if (static_cast<int>(points.size()) < params.min_points) {
    result.reason = "too little seen: " + std::to_string(points.size()) + " obstacle cells";
    return result;
  }
  Point2 centroid{0.0, 0.0};
  for (const Point2& p : points) centroid = centroid + p;
  centroid = (1.0 / static_cast<double>(points.size())) * centroid;
  double r_max = rg.resolution();
  for (Point2& p : points) {
    p = p - centroid;
    r_max = std::max(r_max, Norm(p));
  }
  const FineReference fine = MakeFineReference(reference);
  const FinePose start{initial.yaw, Apply(initial, centroid), 0.0};
  const FinePose refined =
      RefineAround(rg, fine.field, points, start, rotation_window, translation_window, r_max);
  result.score = refined.score;
  result.best_search_score =
      RefineAround(rg, fine.field, points, start, 0.0, 0.0, r_max).score;  // at "initial"
  const double angle = refined.angle;
  const Point2 t = refined.t;
  result.transform = TransformOf(angle, t, centroid);
  CountAgreement(reference, fine.distance, local, result.transform, result);
  Decide(params, /*check_ambiguity=*/false, result);
  return result;
}

}  // namespace vorex
