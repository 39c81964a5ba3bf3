#include "policy/observation.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <tuple>

namespace vorex {
namespace {

float Clamp01(double v) { return static_cast<float>(std::clamp(v, 0.0, 1.0)); }

constexpr double kTwoPi = 2.0 * std::numbers::pi;

}  // namespace

double ObservationSampleAngle(int j, int samples) {
  assert(samples > 0);
  return -std::numbers::pi + kTwoPi * static_cast<double>(j) / static_cast<double>(samples);
}

std::optional<size_t> BeamToward(const LaserScan& scan, double angle) {
  const size_t n = scan.ranges.size();
  const double increment = scan.angle_increment;
  if (n == 0 || !std::isfinite(increment) || increment == 0.0 || !std::isfinite(angle) ||
      !std::isfinite(scan.angle_min)) {
    return std::nullopt;
  }
  // The offset from the first beam, wrapped into [0, 2 pi); the nearest beam is then found
  // from it, from it minus a full turn and plus one (a direction just before angle_min on a
  // full-circle scan belongs to beam 0 or to the last beam).
  const double offset = std::fmod(std::fmod(angle - scan.angle_min, kTwoPi) + kTwoPi, kTwoPi);
  const double half = std::abs(increment) / 2.0;
  std::optional<size_t> best;
  double best_gap = half * (1.0 + 1e-9);
  for (const double turn : {0.0, -kTwoPi, kTwoPi}) {
    const double k = std::round((offset + turn) / increment);
    if (!(k >= 0.0) || k >= static_cast<double>(n)) continue;
    const size_t beam = static_cast<size_t>(k);
    const double gap = std::abs(NormalizeAngle(angle - scan.AngleOf(beam)));
    if (gap < best_gap || (gap == best_gap && best && beam < *best)) {
      best_gap = gap;
      best = beam;
    }
  }
  return best;
}

int ObservationSize(const ObservationConfig& config) {
  return config.lidar_samples + 3 * config.max_other_robots + 2;
}

std::vector<float> MakeObservation(const RobotView& self, std::span<const RobotView> others,
                                   const ObservationConfig& config) {
  assert(config.lidar_samples >= 0 && config.max_other_robots >= 0);
  assert(config.range_max > 0.0 && config.robot_distance_scale > 0.0);
  std::vector<float> obs;
  obs.reserve(static_cast<size_t>(ObservationSize(config)));

  for (int j = 0; j < config.lidar_samples; ++j) {
    const std::optional<size_t> beam =
        self.scan != nullptr
            ? BeamToward(*self.scan, ObservationSampleAngle(j, config.lidar_samples))
            : std::nullopt;
    const double r = beam ? static_cast<double>(self.scan->ranges[*beam]) : INFINITY;
    if (std::isnan(r) || r == INFINITY) {
      obs.push_back(1.0f);
    } else if (r == -INFINITY) {
      obs.push_back(0.0f);
    } else {
      obs.push_back(Clamp01(r / config.range_max));
    }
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
