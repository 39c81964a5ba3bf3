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

Costmap InflateObstacles(const OccupancyGrid& map, const InflationParams& params) {
  const GridGeometry& geometry = map.geometry();
  const std::vector<int8_t>& occupancy = map.data();
  const int64_t n = geometry.cell_count();
  std::vector<uint8_t> cost(static_cast<size_t>(n), Costmap::kFree);
  if (n == 0) return Costmap(geometry, std::move(cost));

  // cv::distanceTransform measures, for every non-zero pixel, the distance to the nearest zero
  // pixel, so the inflation sources are the zeros of the mask.
  cv::Mat mask(geometry.height(), geometry.width(), CV_8UC1);
  bool any_source = false;
  for (int64_t i = 0; i < n; ++i) {
    const int8_t v = occupancy[i];
    const bool source =
        v >= OccupancyGrid::kObstacleThreshold || (v < 0 && params.unknown_is_obstacle);
    mask.data[i] = source ? 0 : 255;
    any_source = any_source || source;
  }
  cv::Mat distance;  // [cells], between cell centres, CV_32F
  if (any_source) {
    cv::distanceTransform(mask, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    assert(distance.isContinuous());
  }

  const double resolution = geometry.resolution();
  const double inscribed = params.robot_radius + kRadiusSlack;
  const double inflated = params.inflation_radius + kRadiusSlack;
  for (int64_t i = 0; i < n; ++i) {
    const int8_t v = occupancy[i];
    if (v >= OccupancyGrid::kObstacleThreshold) {
      cost[i] = Costmap::kLethal;
      continue;
    }
    const bool unknown = v < 0;
    if (unknown && params.unknown_is_obstacle) {
      cost[i] = Costmap::kNoInformation;
      continue;
    }
    const double d = any_source ? resolution * distance.ptr<float>()[i] : INFINITY;  // [m]
    if (d <= inscribed) {
      cost[i] = Costmap::kInscribed;
    } else if (unknown) {
      cost[i] = Costmap::kNoInformation;
    } else if (d <= inflated) {
      const double decay = std::exp(-params.cost_scaling_factor * (d - params.robot_radius));
      cost[i] = static_cast<uint8_t>((Costmap::kInscribed - 1) * decay);
    }
  }
  return Costmap(geometry, std::move(cost));
}

}  // namespace vorex
