#pragma once
// What `vorex sim` and `vorex eval` share: one in-process episode (simulator + coordinator),
// its JSON form and its one-line summary.

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/episode_runner.h"
#include "sim/world.h"
#include "storage/observation_recorder.h"
#include "storage/run_store.h"

namespace vorex {

class Coordinator;

// What --db records of an episode as it runs, beyond the decisions (schema 3).
struct EpisodeRecordingOptions {
  RecordingOptions observations{};  // the pose stream's interval, and the scans or not
  // A merged-map snapshot every this many decision rounds (and always one at the end); 0: only
  // at the end. Unchanged maps are not stored again (RunStore::SaveMapSnapshot).
  int snapshot_every_steps = 1;
};

// What a recorded in-process episode gathered while it ran, for RecordEpisode.
struct EpisodeTrace {
  ObservationRecorder observations;
  std::vector<StepMetrics> metrics;    // one per decision round
  std::vector<MapSnapshot> snapshots;  // every snapshot_every_steps rounds
};

// Called once an episode has ended, with the coordinator that served it (its decisions and
// merged map), the simulator's result and what was recorded on the way (empty without a
// recording).
using EpisodeDone =
    std::function<void(const Coordinator&, const EpisodeResult&, const EpisodeTrace&)>;

// Runs one episode of "strategy" on "world": a fresh Coordinator over the world's extent,
// seeded with config.seed, and the simulated fleet against it.
// "policy": a learned strategy's checkpoint (StrategyOptions::policy; empty: the shipped one).
// "recording": record the episode's observations, cells, metrics and snapshots into the trace
// handed to "done" (none: nothing recorded). Recording only watches: the episode is the same
// with it or without.
EpisodeResult RunInProcess(const World& world, const std::string& strategy,
                           const EpisodeConfig& config, const EpisodeDone& done = nullptr,
                           const std::string& policy = "",
                           const EpisodeRecordingOptions* recording = nullptr);

// Stores a finished in-process episode in "store" as episode "index" of "run": its robots,
// every decision record of the coordinator (the record vorexd stores too) with its outcome,
// the trace's poses, scans, step
// metrics and snapshots, the totals (with the simulator's true coverage), and the
// coordinator's merged map as the final snapshot, all in one transaction. "strategy" and
// "world": the episode's own (empty: the run's). Throws StorageError.
void RecordEpisode(RunStore& store, int64_t run, int index, const EpisodeConfig& config,
                   const Coordinator& coordinator, const EpisodeResult& result,
                   const EpisodeTrace& trace, const std::string& strategy = "",
                   const std::string& world = "");

// The episode as one JSON object: world, strategy, robots, seed, steps, time_s, coverage,
// overlap, path_m, success, end, schedule, wall_s, scans.
nlohmann::json EpisodeJson(const EpisodeResult& result, const std::string& strategy,
                           const EpisodeConfig& config);
// With EpisodeConfig::unknown_start: one line per robot, how the service aligned it
// (AlignmentTrack), for the text output of `vorex sim` and `vorex fleet`.
std::string AlignmentSummary(const EpisodeResult& result);

}  // namespace vorex
