#pragma once
// What `vorex sim` and `vorex eval` share: one in-process episode (simulator + coordinator),
// its JSON form and its one-line summary.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/episode_runner.h"
#include "sim/world.h"

namespace vorex {

class Coordinator;
class RunStore;

// Called once an episode has ended, with the coordinator that served it (its decisions and
// merged map) and the simulator's result.
using EpisodeDone = std::function<void(const Coordinator&, const EpisodeResult&)>;

// Runs one episode of "strategy" on "world": a fresh Coordinator over the world's extent,
// seeded with config.seed, and the simulated fleet against it.
// "policy": a learned strategy's checkpoint (StrategyOptions::policy; empty: the shipped one).
EpisodeResult RunInProcess(const World& world, const std::string& strategy,
                           const EpisodeConfig& config, const EpisodeDone& done = nullptr,
                           const std::string& policy = "");

// Stores a finished in-process episode in "store" as episode "index" of "run": its robots,
// every decision with its outcome, the totals (with the simulator's true coverage), and the
// coordinator's merged map as the final snapshot. Throws StorageError.
void RecordEpisode(RunStore& store, int64_t run, int index, const EpisodeConfig& config,
                   const Coordinator& coordinator, const EpisodeResult& result);

// The episode as one JSON object: world, strategy, robots, seed, steps, time_s, coverage,
// overlap, path_m, success, end, schedule, wall_s, scans.
nlohmann::json EpisodeJson(const EpisodeResult& result, const std::string& strategy,
                           const EpisodeConfig& config);

}  // namespace vorex
