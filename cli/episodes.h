#pragma once
// What `vorex sim` and `vorex eval` share: one in-process episode (simulator + coordinator),
// its JSON form and its one-line summary.

#include <nlohmann/json.hpp>
#include <string>

#include "sim/episode_runner.h"
#include "sim/world.h"

namespace vorex {

// Runs one episode of "strategy" on "world": a fresh Coordinator over the world's extent,
// seeded with config.seed, and the simulated fleet against it.
EpisodeResult RunInProcess(const World& world, const std::string& strategy,
                           const EpisodeConfig& config);

// The episode as one JSON object: world, strategy, robots, seed, steps, time_s, coverage,
// overlap, path_m, success, end, schedule, wall_s, scans.
nlohmann::json EpisodeJson(const EpisodeResult& result, const std::string& strategy,
                           const EpisodeConfig& config);

}  // namespace vorex
