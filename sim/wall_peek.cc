#include "sim/wall_peek.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "policy/wall_prediction.h"

namespace vorex {

WallPeekParams ParseWallPeekParams(std::string_view spec) {
  WallPeekParams out;
  std::string rest(kWallPeekStrategyName);  // joint's keys
  std::string_view items = spec.substr(std::min(spec.size(), spec.find(':')));
  while (!items.empty()) {
    items.remove_prefix(1);  // the ':'
    const size_t next = items.find(':');
    const std::string item(items.substr(0, next));
    items = next == std::string_view::npos ? "" : items.substr(next);
    const std::string key = "band=";
    if (item.substr(0, key.size()) != key) {
      rest += ":" + item;
      continue;
    }
    size_t used = 0;
    double v = -1.0;
    try {
      v = std::stod(item.substr(key.size()), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() - key.size() || !(v > 0.0 && v <= 100.0)) {
      throw std::invalid_argument("peek: band must be in (0, 100] metres, got \"" + item + "\"");
    }
    out.band_m = v;
  }
  out.joint = ParseJointPlannerParams(rest, kWallPeekStrategyName, out.joint);
  if (out.joint.wall_threshold > 0.0) {
    throw std::invalid_argument("peek: walls= is the learned predictor's; peek uses the truth");
  }
  return out;
}

OccupancyGrid WallPeekModel(const OccupancyGrid& map, const OccupancyGrid& truth, double band_m) {
  const GridGeometry& g = map.geometry();
  if (truth.geometry().width() != g.width() || truth.geometry().height() != g.height()) {
    throw std::invalid_argument("WallPeekModel: the truth's grid differs from the map's");
  }
  OccupancyGrid model = OptimisticModel(map);
  const int steps = static_cast<int>(std::floor(band_m / g.resolution() + 1e-9));
  const std::vector<int8_t>& in = map.data();
  const std::vector<int8_t>& walls = truth.data();
  std::vector<int8_t>& out = model.mutable_data();
  WithinSteps(
      g.size(), [&](int i) { return in[i] >= 0; }, steps,
      [&](int j) {
        if (walls[j] >= OccupancyGrid::kObstacleThreshold) out[j] = kOccupied;
      });
  return model;
}

WallPeekStrategy::WallPeekStrategy(const World& world, WallPeekParams params)
    : world_(&world), params_(params), planner_(params.joint) {}

void WallPeekStrategy::Reset(uint64_t /*seed*/) { planner_.Reset(); }

std::vector<DecisionRecord> WallPeekStrategy::Decide(const DecisionContext& context,
                                                     Deadline deadline) {
  if (deadline.Expired()) return CompleteOutOfTime(context, {});
  model_ = WallPeekModel(context.map, world_->truth(), params_.band_m);
  return planner_.Plan(model_, /*same_model=*/false, context, deadline);
}

}  // namespace vorex
