#include <cstdio>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/episodes.h"
#include "policy/strategy.h"
#include "sim/truth_strategies.h"
#include "storage/run_store.h"
#include "web_export/map_image.h"

namespace vorex {

EpisodeConfig MakeEpisodeConfig(const EpisodeFlags& flags, uint64_t seed) {
  EpisodeConfig config;
  config.robots = flags.robots;
  config.seed = seed;
  config.max_steps = flags.max_steps;
  config.max_time_s = flags.max_time_s;
  config.target_coverage = flags.target_coverage;
  config.schedule = flags.schedule == "async" ? Schedule::kAsync : Schedule::kSync;
  config.spec.lidar.range_noise_stddev = flags.noise_m;
  config.unknown_start = flags.unknown_start;
  config.odom_drift = flags.odom_drift;
  config.start_spread_m = flags.start_spread_m;
  config.alignment_confirmations = flags.alignment_confirmations;
  config.alignment_witnesses = flags.alignment_witnesses;
  return config;
}

World LoadWorldOrUsageError(const std::string& spec) {
  try {
    return MakeWorld(spec);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--world: ") + e.what());
  } catch (const std::runtime_error& e) {  // a map file that does not load
    throw UsageError(std::string("--world: ") + e.what());
  }
}

void CheckStrategy(const std::string& name, const char* flag, const std::string& policy) {
  if (IsGroundTruthStrategy(name)) {  // made with the world by RunInProcess
    try {
      CheckGroundTruthStrategy(name);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string(flag) + ": " + e.what());
    }
    return;
  }
  try {
    MakeStrategy(name, StrategyOptions{policy});
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(flag) + ": " + e.what());
  } catch (const std::runtime_error& e) {  // a learned strategy's checkpoint that does not load
    throw UsageError(std::string(policy.empty() ? flag : "--policy") + ": " + e.what());
  }
}

void AddSimOptions(CLI::App& app, SimOptions& o) {
  AddWorldFlags(app, o.world, o.seed, o.episodes);
  app.add_option("--strategy", o.strategy,
                 "Exploration strategy (see `vorex eval --help`; `oracle` sees the ground truth)")
      ->capture_default_str();
  app.add_flag("--json", o.json, "Print one JSON object per episode, one per line");
  app.add_flag("-v,--verbose", o.verbose, "Print every robot's goals and their outcomes to stderr");
  app.add_option("--db", o.db,
                 "Record the run (episodes, robots, decisions, poses, metrics, maps) in this "
                 "SQLite file; see `vorex runs` and `vorex export`");
  app.add_option(
      "--policy", o.policy,
      "Checkpoint of a learned strategy (vrptr, vrmatd3, rmatd3, matd3, mappo) [default: the "
      "one shipped in policies/]");
  app.add_option("--png", o.png,
                 "Draw the last episode's explored map, trajectories and goals to this PNG");
  AddEpisodeFlags(app, o.episode);
  AddRecordFlags(app, o.record);
}

nlohmann::json RecordedRunConfig(const EpisodeFlags& episode, const RecordFlags& record) {
  return {{"robots", episode.robots},
          {"schedule", episode.schedule},
          {"max_time_s", episode.max_time_s},
          {"target_coverage", episode.target_coverage},
          {"lidar_noise_m", episode.noise_m},
          {"pose_interval_s", record.pose_interval_s},
          {"record_scans", record.record_scans},
          {"snapshot_every", record.snapshot_every}};
}

EpisodeRecordingOptions MakeRecordingOptions(const RecordFlags& flags) {
  return {{flags.pose_interval_s, flags.record_scans}, flags.snapshot_every};
}

int RunSim(const SimOptions& o) {
  CheckStrategy(o.strategy, "--strategy", o.policy);
  const World world = LoadWorldOrUsageError(o.world);
  std::optional<RunStore> store;
  RunId run{};
  if (!o.db.empty()) {
    store.emplace(o.db);
    nlohmann::json run_config = RecordedRunConfig(o.episode, o.record);
    run_config["seed"] = o.seed;
    run_config["episodes"] = o.episodes;
    run = store->CreateRun({o.strategy, o.world, run_config.dump(), ""});
  }
  const EpisodeRecordingOptions recording = MakeRecordingOptions(o.record);
  for (int k = 0; k < o.episodes; ++k) {
    const EpisodeConfig config = MakeEpisodeConfig(o.episode, o.seed + k);
    EpisodeDone record = nullptr;
    if (store) {
      record = [&](const Coordinator& coordinator, const EpisodeResult& result,
                   const EpisodeTrace& trace) {
        RecordEpisode(*store, run.value, k, config, coordinator, result, trace);
      };
    }
    const EpisodeResult r =
        RunInProcess(world, o.strategy, config, record, o.policy, store ? &recording : nullptr);
    if (o.json) {
      std::cout << EpisodeJson(r, o.strategy, config).dump() << std::endl;
    } else {
      std::printf(
          "%s | %s | %d robots | seed %llu | %s\n"
          "  steps %d  time %.1f s (simulated)  coverage %.1f%%  overlap %.1f%%  path %.1f m\n"
          "  ended: %s  wall %.3f s  (%.0fx real time)\n",
          r.world.c_str(), o.strategy.c_str(), r.robots, static_cast<unsigned long long>(r.seed),
          r.success ? "SUCCESS" : "not reached", r.steps, r.time_s, 100.0 * r.coverage,
          100.0 * r.overlap, r.path_m, std::string(ToString(r.end)).c_str(), r.wall_s,
          r.wall_s > 0 ? r.time_s / r.wall_s : 0.0);
      if (config.unknown_start) std::fputs(AlignmentSummary(r).c_str(), stdout);
    }
    if (o.verbose) {
      for (const RobotTrack& t : r.tracks) {
        for (size_t g = 0; g < t.goals.size(); ++g) {
          std::fprintf(stderr, "%s goal %zu (%.2f, %.2f): %s\n", t.name.c_str(), g + 1,
                       t.goals[g].x, t.goals[g].y,
                       g < t.outcomes.size() ? std::string(ToString(t.outcomes[g])).c_str()
                                             : "(in progress)");
        }
      }
    }
    if (!o.png.empty() && k + 1 == o.episodes) WriteEpisodePng(world, r, o.png);
  }
  if (store) {
    store->FinishRun(run);
    if (!o.json)
      std::printf("recorded as run %lld in %s\n", static_cast<long long>(run.value), o.db.c_str());
  }
  return 0;
}

}  // namespace vorex
