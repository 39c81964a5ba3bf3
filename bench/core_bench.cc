// Benchmarks of the hot paths under the simulator: one 720-beam scan (ray casting), its
// integration into a log-odds map, inflation and A* across the hall world.

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/astar.h"
#include "core/costmap.h"
#include "core/log_odds_map.h"
#include "sim/lidar.h"
#include "sim/world.h"

namespace vorex {
namespace {

const World& Hall() {
  static const World world = MakeWorld("hall");
  return world;
}

Pose2 StartOf(const World& world) { return world.SampleStarts(1, 0.105, 3).front(); }

void BM_SimulateScan720(benchmark::State& state) {
  const World& world = Hall();
  const Pose2 pose = StartOf(world);
  const LidarSpec spec;
  std::mt19937_64 rng(1);
  for (auto _ : state) {
    LaserScan scan = SimulateScan(world, pose, spec, {}, rng);
    benchmark::DoNotOptimize(scan.ranges.data());
  }
  state.SetItemsProcessed(state.iterations() * spec.beams);
}
BENCHMARK(BM_SimulateScan720)->Unit(benchmark::kMicrosecond);

// Two scans from two poses, integrated in turn, so that every call traces its beams afresh
// (LogOddsMap reuses the trace of a scan integrated twice in a row into another map).
void BM_IntegrateScan720(benchmark::State& state) {
  const World& world = Hall();
  const std::vector<Pose2> poses = world.SampleStarts(2, 0.105, 3);
  std::mt19937_64 rng(1);
  const LaserScan scans[2] = {SimulateScan(world, poses[0], LidarSpec{}, {}, rng),
                              SimulateScan(world, poses[1], LidarSpec{}, {}, rng)};
  LogOddsMap map(world.geometry());
  int k = 0;
  for (auto _ : state) {
    map.Integrate(poses[k], scans[k]);
    k ^= 1;
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_IntegrateScan720)->Unit(benchmark::kMicrosecond);

void BM_InflateHall(benchmark::State& state) {
  const World& world = Hall();
  for (auto _ : state) {
    Costmap costmap = InflateObstacles(world.truth(), InflationParams{});
    benchmark::DoNotOptimize(costmap.data().data());
  }
}
BENCHMARK(BM_InflateHall)->Unit(benchmark::kMillisecond);

void BM_AStarAcrossHall(benchmark::State& state) {
  const World& world = Hall();
  const Costmap costmap = InflateObstacles(world.truth(), InflationParams{});
  // From near one corner to near the opposite one, both on free space.
  Cell start = *world.geometry().CellOf({1.0, 1.0});
  Cell goal = *world.geometry().CellOf(
      {world.geometry().width_m() - 1.0, world.geometry().height_m() - 1.0});
  PlanOptions options;
  options.allow_unknown = false;
  int64_t length_cm = 0;
  for (auto _ : state) {
    PlanResult plan = PlanPath(costmap, start, goal, options);
    length_cm = static_cast<int64_t>(plan.length_m * 100);
    benchmark::DoNotOptimize(plan.cells.data());
  }
  state.counters["path_m"] = length_cm / 100.0;
}
BENCHMARK(BM_AStarAcrossHall)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vorex
