#include "policy/observation.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <tuple>

namespace vorex {
namespace {

float Clamp01(double v) { return static_cast<float>(std::clamp(v, 0.0, 1.0)); }

}  // namespace

int ObservationSize(const ObservationConfig& config) {
  return config.lidar_samples + 3 * config.max_other_robots + 2;
}

std::vector<float> MakeObservation(const RobotView& self, std::span<const RobotView> others,
                                   const ObservationConfig& config) {
  assert(config.lidar_samples >= 0 && config.max_other_robots >= 0);
  assert(config.range_max > 0.0 && config.robot_distance_scale > 0.0);
  std::vector<float> obs;
  obs.reserve(static_cast<size_t>(ObservationSize(config)));

  const size_t samples = static_cast<size_t>(config.lidar_samples);
  const size_t beams = self.scan != nullptr ? self.scan->ranges.size() : 0;
  for (size_t i = 0; i < samples; ++i) {
    if (beams == 0) {
      obs.push_back(1.0f);
      continue;
    }
    const double r = self.scan->ranges[i * beams / samples];
    obs.push_back(std::isfinite(r) ? Clamp01(r / config.range_max) : 1.0f);
  }

  const Point2 p = self.pose.position();
  struct Other {
    double distance;  // [m]
    RobotId id;
    Point2 position;  // [m]
  };
  std::vector<Other> candidates;
  for (const RobotView& o : others) {
    if (o.id == self.id || !std::isfinite(o.pose.x) || !std::isfinite(o.pose.y)) continue;
    candidates.push_back({Distance(p, o.pose.position()), o.id, o.pose.position()});
  }
  std::sort(candidates.begin(), candidates.end(), [](const Other& a, const Other& b) {
    return std::tie(a.distance, a.id) < std::tie(b.distance, b.id);
  });
  const size_t k = static_cast<size_t>(config.max_other_robots);
  for (size_t j = 0; j < k; ++j) {
    if (j >= candidates.size()) {
      obs.insert(obs.end(), {1.0f, 0.0f, 0.0f});
      continue;
    }
    const Other& o = candidates[j];
    const Point2 d = o.position - p;
    const double bearing = NormalizeAngle(std::atan2(d.y, d.x) - self.pose.yaw);
    obs.push_back(Clamp01(o.distance / config.robot_distance_scale));
    obs.push_back(static_cast<float>(std::sin(bearing)));
    obs.push_back(static_cast<float>(std::cos(bearing)));
  }

  obs.push_back(static_cast<float>(std::sin(self.pose.yaw)));
  obs.push_back(static_cast<float>(std::cos(self.pose.yaw)));
  assert(obs.size() == static_cast<size_t>(ObservationSize(config)));
  return obs;
}

}  // namespace vorex
