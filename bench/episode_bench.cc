// One full 2-robot hall episode with the nearest-frontier strategy, in-process: simulated
// seconds per wall second is the figure the README reports.

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include "server/coordinator.h"
#include "sim/episode_runner.h"
#include "sim/world.h"

namespace vorex {
namespace {

void RunHallEpisode(benchmark::State& state, const char* strategy) {
  const World world = MakeWorld("hall");
  double sim_s = 0.0, wall_s = 0.0, coverage = 0.0;
  int64_t episodes = 0;
  for (auto _ : state) {
    EpisodeConfig config;
    config.robots = 2;
    config.seed = 7;
    CoordinatorConfig cc;
    cc.map_geometry = world.geometry();
    cc.strategy = strategy;
    cc.seed = config.seed;
    Coordinator coordinator(cc);
    const EpisodeResult r = RunEpisode(world, config, coordinator);
    sim_s += r.time_s;
    wall_s += r.wall_s;
    coverage += r.coverage;
    ++episodes;
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["sim_s_per_wall_s"] = sim_s / wall_s;
  state.counters["sim_s"] = sim_s / episodes;
  state.counters["coverage"] = coverage / episodes;
  state.counters["peak_rss_MB"] = usage.ru_maxrss / 1024.0;
}

void BM_HallEpisodeNearest(benchmark::State& state) { RunHallEpisode(state, "nearest"); }
BENCHMARK(BM_HallEpisodeNearest)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_HallEpisodeCost(benchmark::State& state) { RunHallEpisode(state, "cost"); }
BENCHMARK(BM_HallEpisodeCost)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace vorex
