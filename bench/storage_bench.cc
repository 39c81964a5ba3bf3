// What storing one decision costs (RunStore::RecordDecision, one commit), with
// synchronous=NORMAL and FULL, and what one decision round of vorexd stores with its
// checkpoint (BM_StoreRound, below), FULL (an fsync per commit:
// vorexd's default, storage.synchronous). The database is a file in the system's temp
// directory: on a disk, FULL's cost is that disk's fsync.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "proto/episode_state.pb.h"
#include "server/coordinator.h"
#include "sim/lidar.h"
#include "sim/world.h"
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

// What vorexd stores with one sync decision round of "robots" robots (server/decision_hub.h,
// Deliver): the round's decisions and the open episode's checkpoint in one transaction with
// synchronous=FULL, one fsync for the round. Mode 0: the decisions only (no checkpoint,
// storage.checkpoint: false); 1: with the state (the coordinator's robots and goals; what is
// written with every round when the map is not); 2: with the state and the merged map (the
// default, storage.checkpoint_map_every_rounds: 1). World 0: the hall (400 x 400 cells at
// 0.1 m); 1: Nav2's warehouse (1006 x 1674 at 0.03 m), each with the robots' scans of 64 poses
// integrated. Serialization and compression are timed with the writes, as in the hub.
void BM_StoreRound(benchmark::State& state) {
  const int world_index = static_cast<int>(state.range(0));
  const int robots = static_cast<int>(state.range(1));
  const int mode = static_cast<int>(state.range(2));
  std::string spec = "hall";
  if (world_index == 1) {
    const char* source = std::getenv("VOREX_SOURCE_DIR");
    spec = (std::filesystem::path(source != nullptr ? source : ".") / ".." / "shared" / "maps" /
            "nav2" / "warehouse.yaml")
               .string();
    if (!std::filesystem::exists(spec)) {
      state.SkipWithError("../shared/maps/nav2/warehouse.yaml not found: run from the source");
      return;
    }
  }
  const World world = MakeWorld(spec);
  CoordinatorConfig config;
  config.map_geometry = world.geometry();
  config.strategy = "nearest";
  Coordinator coordinator(config);
  const RobotSpec robot;
  const std::vector<Pose2> starts = world.SampleStarts(robots, robot.radius, 3);
  for (int k = 0; k < robots; ++k) {
    coordinator.Register({"robot" + std::to_string(k), robot, starts[static_cast<size_t>(k)]});
  }
  std::mt19937_64 rng(5);
  int k = 0;
  for (const Pose2& pose : world.SampleStarts(64, robot.radius, 11)) {
    coordinator.Observe(RobotId(k % robots), 0.2 * k, pose,
                        SimulateScan(world, pose, robot.lidar, {}, rng));
    ++k;
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vorex-round-bench-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  size_t state_bytes = 0, map_bytes = 0;
  {
    RunStore store(dir / "bench.db", RunStoreOptions{.synchronous_full = true});
    const RunId run = store.CreateRun({.strategy = "nearest", .world = "bench"});
    const EpisodeId episode = store.BeginEpisode(run, 0, 1);
    for (int r = 0; r < robots; ++r) store.AddRobot(episode, r, "robot" + std::to_string(r), robot);
    int round = 0;
    for (auto _ : state) {
      ++round;
      Transaction transaction(store.database());
      for (int r = 0; r < robots; ++r) {
        NewDecision d;
        d.episode = episode;
        d.robot_index = r;
        d.step = round;
        d.stamp_s = 0.5 * round;
        d.pose = starts[static_cast<size_t>(r)];
        d.target = Point2{3.0, 4.0};
        benchmark::DoNotOptimize(store.RecordDecision(d));
      }
      if (mode >= 1) {
        state::CoordinatorState saved;
        coordinator.SaveState(saved);
        const std::string bytes = saved.SerializeAsString();
        state_bytes = bytes.size();
        const std::span<const uint8_t> view(reinterpret_cast<const uint8_t*>(bytes.data()),
                                            bytes.size());
        if (mode == 2) {
          state::LogOddsCells cells;
          coordinator.SaveMap(cells);
          const std::string map = cells.SerializeAsString();
          map_bytes = map.size();
          store.SaveEpisodeCheckpoint(
              episode, round, view,
              std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(map.data()), map.size()));
        } else {
          store.SaveEpisodeCheckpoint(episode, round, view);
        }
      }
      transaction.Commit();
    }
  }
  std::filesystem::remove_all(dir);
  const char* modes[] = {"decisions only", "+ state", "+ state and map"};
  state.SetLabel(std::string(world_index == 1 ? "warehouse" : "hall") + ", " +
                 std::to_string(robots) + " robots, " + modes[mode] + " (state " +
                 std::to_string(state_bytes / 1024) + " KiB, map " +
                 std::to_string(map_bytes / 1024) + " KiB uncompressed)");
}
BENCHMARK(BM_StoreRound)
    ->ArgsProduct({{0, 1}, {8, 64}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace vorex
