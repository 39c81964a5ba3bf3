// What storing one decision costs (RunStore::RecordDecision, one commit, as vorexd stores each
// decision before its Goal is sent), with synchronous=NORMAL and FULL (an fsync per commit:
// vorexd's default, storage.synchronous). The database is a file in the system's temp
// directory: on a disk, FULL's cost is that disk's fsync.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "storage/run_store.h"

namespace vorex {
namespace {

void BM_RecordDecision(benchmark::State& state) {
  const bool full = state.range(0) != 0;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("vorex-storage-bench-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    RunStore store(dir / "bench.db", RunStoreOptions{.synchronous_full = full});
    const RunId run = store.CreateRun({.strategy = "nearest", .world = "bench"});
    const EpisodeId episode = store.BeginEpisode(run, 0, 1);
    store.AddRobot(episode, 0, "robot0", RobotSpec{});
    int step = 0;
    for (auto _ : state) {
      NewDecision d;
      d.episode = episode;
      d.robot_index = 0;
      d.step = ++step;
      d.stamp_s = 0.5 * step;
      d.pose = {1.0, 2.0, 0.5};
      d.target = Point2{3.0, 4.0};
      benchmark::DoNotOptimize(store.RecordDecision(d));
    }
  }
  std::filesystem::remove_all(dir);
  state.SetLabel(full ? "synchronous=FULL" : "synchronous=NORMAL");
}
BENCHMARK(BM_RecordDecision)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace vorex
