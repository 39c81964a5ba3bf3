#include "core/costmap.h"

#include <cassert>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>

namespace vorex {
namespace {

// Slack on radius comparisons [m], so that a cell exactly "robot_radius" away from an obstacle
// counts as within it despite rounding in distance * resolution.
constexpr double kRadiusSlack = 1e-9;

}  // namespace

Costmap::Costmap(GridGeometry geometry, std::vector<uint8_t> cost)
    : geometry_(geometry), cost_(std::move(cost)) {
  assert(static_cast<int64_t>(cost_.size()) == geometry_.cell_count());
}

namespace {

// Computes the costs of the cells of "out" (a box of "map") from the obstacles in "source" (a
// box holding "out" and every cell within the inflation radius of it), into "cost" (a
// full-map array).
void InflateBox(const OccupancyGrid& map, const InflationParams& params, CellBox source,
                CellBox out, std::vector<uint8_t>& cost) {
  const GridGeometry& geometry = map.geometry();
  const std::vector<int8_t>& occupancy = map.data();
  const int sw = source.x1 - source.x0, sh = source.y1 - source.y0;
  if (sw <= 0 || sh <= 0 || out.empty()) return;

  // cv::distanceTransform measures, for every non-zero pixel, the distance to the nearest zero
  // pixel, so the inflation sources are the zeros of the mask.
  cv::Mat mask(sh, sw, CV_8UC1);
  bool any_source = false;
  for (int y = 0; y < sh; ++y) {
    const int8_t* row = occupancy.data() + geometry.IndexOf({source.x0, source.y0 + y});
    uint8_t* m = mask.ptr<uint8_t>(y);
    for (int x = 0; x < sw; ++x) {
      const int8_t v = row[x];
      const bool is_source =
          v >= OccupancyGrid::kObstacleThreshold || (v < 0 && params.unknown_is_obstacle);
      m[x] = is_source ? 0 : 255;
      any_source = any_source || is_source;
    }
  }
  cv::Mat distance;  // [cells], between cell centres, CV_32F
  if (any_source) {
    cv::distanceTransform(mask, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  }

  const double inscribed = params.robot_radius + kRadiusSlack;
  const double inflated = params.inflation_radius + kRadiusSlack;
  for (int y = out.y0; y < out.y1; ++y) {
    const float* drow = any_source ? distance.ptr<float>(y - source.y0) - source.x0 : nullptr;
    for (int x = out.x0; x < out.x1; ++x) {
      const int64_t i = geometry.IndexOf({x, y});
      const int8_t v = occupancy[i];
      uint8_t c = Costmap::kFree;
      if (v >= OccupancyGrid::kObstacleThreshold) {
        c = Costmap::kLethal;
      } else if (v < 0 && params.unknown_is_obstacle) {
        c = Costmap::kNoInformation;
      } else {
        const double d = any_source ? geometry.LengthOf(drow[x]) : INFINITY;  // [m]
        if (d <= inscribed) {
          c = Costmap::kInscribed;
        } else if (v < 0) {
          c = Costmap::kNoInformation;
        } else if (d <= inflated) {
          const double decay = std::exp(-params.cost_scaling_factor * (d - params.robot_radius));
          c = static_cast<uint8_t>((Costmap::kInscribed - 1) * decay);
        }
      }
      cost[i] = c;
    }
  }
}

}  // namespace

Costmap InflateObstacles(const OccupancyGrid& map, const InflationParams& params) {
  const GridGeometry& geometry = map.geometry();
  std::vector<uint8_t> cost(static_cast<size_t>(geometry.cell_count()), Costmap::kFree);
  const CellBox all{0, 0, geometry.width(), geometry.height()};
  InflateBox(map, params, all, all, cost);
  return Costmap(geometry, std::move(cost));
}

void Costmap::Reinflate(const OccupancyGrid& map, const InflationParams& params, CellBox changed) {
  assert(map.geometry() == geometry_);
  if (changed.empty()) return;
  // Cells whose cost can change, and the obstacles that can reach them. The distance
  // transform is exact within the source box for every output cell, since any obstacle
  // nearer than the inflation radius to an output cell lies inside it; farther obstacles only
  // matter beyond the radius, where the cost is 0 either way.
  const int reach = geometry_.CeilCells(params.inflation_radius) + 1;
  const CellBox out = geometry_.Clip(changed.Grown(reach));
  const CellBox source = geometry_.Clip(out.Grown(reach));
  InflateBox(map, params, source, out, cost_);
}

}  // namespace vorex
