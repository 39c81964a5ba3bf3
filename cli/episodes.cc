#include "cli/episodes.h"

#include "server/coordinator.h"
#include "sim/oracle_strategy.h"
#include "storage/run_store.h"

namespace vorex {

EpisodeResult RunInProcess(const World& world, const std::string& strategy,
                           const EpisodeConfig& config, const EpisodeDone& done,
                           const std::string& policy) {
  CoordinatorConfig coordinator_config;
  coordinator_config.map_geometry = world.geometry();
  coordinator_config.strategy = strategy;
  coordinator_config.policy = policy;
  coordinator_config.seed = config.seed;
  coordinator_config.inflation.robot_radius = config.spec.radius;
  // The oracle sees the ground truth, so it is made here with the world, not by name.
  Coordinator coordinator =
      strategy == kOracleStrategyName
          ? Coordinator(coordinator_config, std::make_unique<OracleStrategy>(world))
          : Coordinator(coordinator_config);
  EpisodeResult result = RunEpisode(world, config, coordinator);
  if (done) done(coordinator, result);
  return result;
}

namespace {

EpisodeStatus StatusOf(EpisodeEnd end) {
  switch (end) {
    case EpisodeEnd::kCoverage:
      return EpisodeStatus::kSuccess;
    case EpisodeEnd::kStepCap:
      return EpisodeStatus::kStepCap;
    case EpisodeEnd::kTimeCap:
      return EpisodeStatus::kTimeCap;
    case EpisodeEnd::kNoFrontier:
    case EpisodeEnd::kStalled:  // schema v1 has no "stalled": nothing useful was left either
      return EpisodeStatus::kNoFrontier;
  }
  return EpisodeStatus::kNoFrontier;
}

}  // namespace

void RecordEpisode(RunStore& store, int64_t run, int index, const EpisodeConfig& config,
                   const Coordinator& coordinator, const EpisodeResult& result) {
  Transaction transaction(store.database());
  const EpisodeId episode = store.BeginEpisode(RunId{run}, index, result.seed);
  for (size_t r = 0; r < result.tracks.size(); ++r) {
    store.AddRobot(episode, static_cast<int>(r), result.tracks[r].name, config.spec);
  }
  for (const DecisionRecord& d : coordinator.decisions()) {
    const DecisionId id =
        store.RecordDecision({episode, d.robot.value, d.step, d.stamp_s, d.pose, d.target, {}});
    if (d.target && d.outcome != GoalStatus::kActive) {
      store.SetDecisionOutcome(id, d.outcome, d.stamp_s);
    }
  }
  const OccupancyGrid merged = coordinator.merged_map().ToOccupancyGrid();
  store.SaveMapSnapshot(episode, result.steps, merged);
  EpisodeTotals totals;
  totals.status = StatusOf(result.end);
  totals.steps = result.steps;
  totals.time_s = result.time_s;
  totals.coverage = static_cast<double>(merged.CountKnown()) /
                    static_cast<double>(std::max<int64_t>(1, merged.geometry().cell_count()));
  totals.overlap = result.overlap;
  totals.path_m = result.path_m;
  totals.true_coverage = result.coverage;
  store.EndEpisode(episode, totals);
  transaction.Commit();
}

nlohmann::json EpisodeJson(const EpisodeResult& r, const std::string& strategy,
                           const EpisodeConfig& config) {
  return {
      {"world", r.world},
      {"strategy", strategy},
      {"robots", r.robots},
      {"seed", r.seed},
      {"schedule", std::string(ToString(config.schedule))},
      {"steps", r.steps},
      {"time_s", r.time_s},
      {"coverage", r.coverage},
      {"overlap", r.overlap},
      {"path_m", r.path_m},
      {"success", r.success},
      {"end", std::string(ToString(r.end))},
      {"scans", r.scans},
      {"wall_s", r.wall_s},
  };
}

}  // namespace vorex
