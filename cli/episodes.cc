#include "cli/episodes.h"

#include <algorithm>
#include <cstdio>
#include <numbers>

#include "core/coverage.h"
#include "server/coordinator.h"
#include "sim/truth_strategies.h"
#include "storage/run_store.h"

namespace vorex {
namespace {

// The coordinator with a recorder in front: every call is passed on unchanged (the episode is
// the same as without it); on the way it notes what the database keeps for viewers.
class RecordingService final : public DecisionService {
 public:
  RecordingService(Coordinator& coordinator, const EpisodeRecordingOptions& options,
                   EpisodeTrace& trace)
      : coordinator_(coordinator), options_(options), trace_(trace) {}

  RobotId Register(const RobotHello& hello) override { return coordinator_.Register(hello); }
  void Observe(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) override {
    trace_.observations.Observe(robot.value, stamp_s, pose, scan);
    coordinator_.Observe(robot, stamp_s, pose, scan);
  }
  std::vector<GoalReply> RequestGoals(std::span<const RobotId> robots, double stamp_s) override {
    std::vector<GoalReply> replies = coordinator_.RequestGoals(robots, stamp_s);
    NoteRound(replies, stamp_s);
    return replies;
  }
  void ReportOutcome(RobotId robot, GoalStatus status, double stamp_s) override {
    coordinator_.ReportOutcome(robot, status, stamp_s);
  }
  void Leave(RobotId robot) override { coordinator_.Leave(robot); }
  OdomAlignment alignment(RobotId robot) const override { return coordinator_.alignment(robot); }

 private:
  // The round's metrics and, every snapshot_every_steps rounds, the merged map. The decisions
  // themselves (cells included) are the coordinator's records, stored by RecordEpisode.
  void NoteRound(const std::vector<GoalReply>& /*replies*/, double stamp_s) {
    const LogOddsMap& map = coordinator_.merged_map();
    ++rounds_;
    trace_.metrics.push_back(
        {coordinator_.step(), stamp_s, KnownShare(map), ExploredFreeArea(map), std::nullopt});
    if (options_.snapshot_every_steps > 0 && rounds_ % options_.snapshot_every_steps == 0) {
      trace_.snapshots.push_back({coordinator_.step(), map.ToOccupancyGrid()});
    }
  }

  Coordinator& coordinator_;
  const EpisodeRecordingOptions& options_;
  EpisodeTrace& trace_;
  int rounds_ = 0;
};

}  // namespace

EpisodeResult RunInProcess(const World& world, const std::string& strategy,
                           const EpisodeConfig& config, const EpisodeDone& done,
                           const std::string& policy, const EpisodeRecordingOptions* recording) {
  CoordinatorConfig coordinator_config;
  coordinator_config.map_geometry = config.unknown_start
                                        ? UnknownStartMapGeometry(world.geometry(), config.seed)
                                        : world.geometry();
  coordinator_config.strategy = strategy;
  coordinator_config.policy = policy;
  coordinator_config.seed = config.seed;
  coordinator_config.inflation.robot_radius = config.spec.radius;
  coordinator_config.alignment.confirmations = config.alignment_confirmations;
  coordinator_config.alignment.witness_scans = config.alignment_witnesses;
  // The oracle sees the ground truth, so it is made here with the world, not by name.
  Coordinator coordinator =
      IsGroundTruthStrategy(strategy)
          ? Coordinator(coordinator_config, MakeGroundTruthStrategy(strategy, world))
          : Coordinator(coordinator_config);
  EpisodeTrace trace{
      ObservationRecorder(recording ? recording->observations : RecordingOptions{}), {}, {}};
  EpisodeResult result;
  if (recording) {
    RecordingService recorder(coordinator, *recording, trace);
    result = RunEpisode(world, config, recorder);
  } else {
    result = RunEpisode(world, config, coordinator);
  }
  if (done) done(coordinator, result, trace);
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
      return EpisodeStatus::kNoFrontier;
    case EpisodeEnd::kStalled:
      return EpisodeStatus::kStalled;
    case EpisodeEnd::kDone:  // the service's target coverage (SCHEMA.md: success)
      return EpisodeStatus::kSuccess;
    case EpisodeEnd::kStopped:
      return EpisodeStatus::kStopped;
    case EpisodeEnd::kReturnedHome:
      return EpisodeStatus::kReturnedHome;
  }
  return EpisodeStatus::kNoFrontier;
}

}  // namespace

void RecordEpisode(RunStore& store, int64_t run, int index, const EpisodeConfig& config,
                   const Coordinator& coordinator, const EpisodeResult& result,
                   const EpisodeTrace& trace, const std::string& strategy,
                   const std::string& world) {
  Transaction transaction(store.database());
  const EpisodeId episode = store.BeginEpisode(RunId{run}, index, result.seed, strategy, world);
  for (size_t r = 0; r < result.tracks.size(); ++r) {
    store.AddRobot(episode, static_cast<int>(r), result.tracks[r].name, config.spec,
                   config.unknown_start ? GoalFrame::kOdom : GoalFrame::kMap);
  }
  for (const auto& [robot, alignment] : coordinator.alignment_log()) {
    store.RecordAlignment(episode, {robot.value, alignment});
  }
  const GridGeometry& geometry = coordinator.merged_map().geometry();
  for (const AnsweredDecision& d : coordinator.decisions()) {
    const DecisionId id =
        store.RecordDecision(ToNewDecision(episode, d.step, d.stamp_s, d, geometry));
    if (d.target && d.outcome != GoalStatus::kActive) {
      store.SetDecisionOutcome(id, d.outcome, d.outcome_stamp_s.value_or(d.stamp_s));
    }
  }
  store.RecordPoses(episode, trace.observations.poses());
  store.RecordScans(episode, trace.observations.scans());
  for (const StepMetrics& m : trace.metrics) store.RecordStepMetrics(episode, m);
  for (const MapSnapshot& s : trace.snapshots) store.SaveMapSnapshot(episode, s.step, s.grid);
  const OccupancyGrid merged = coordinator.merged_map().ToOccupancyGrid();
  store.SaveMapSnapshot(episode, result.steps, merged);
  EpisodeTotals totals;
  totals.status = StatusOf(result.end);
  totals.steps = result.steps;
  totals.time_s = result.time_s;
  totals.coverage = KnownShare(coordinator.merged_map());
  totals.overlap = result.overlap;
  totals.path_m = result.path_m;
  totals.true_coverage = result.coverage;
  store.EndEpisode(episode, totals);
  transaction.Commit();
}

nlohmann::json EpisodeJson(const EpisodeResult& r, const std::string& strategy,
                           const EpisodeConfig& config) {
  nlohmann::json j = {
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
  if (config.unknown_start) {
    nlohmann::json robots = nlohmann::json::array();
    for (const RobotTrack& t : r.tracks) {
      const AlignmentTrack& a = t.alignment;
      robots.push_back({{"robot", t.name},
                        {"aligned_s", a.aligned_s ? nlohmann::json(*a.aligned_s) : nullptr},
                        {"aligned_at_end", a.aligned_at_end},
                        {"estimates", a.revisions},
                        {"wrong", a.wrong},
                        {"undone", a.undone},
                        {"error_m", a.error_m},
                        {"error_deg", a.error_rad * 180.0 / std::numbers::pi}});
    }
    j["alignment"] = std::move(robots);
    j["odom_drift"] = config.odom_drift;
  }
  return j;
}

std::string AlignmentSummary(const EpisodeResult& r) {
  std::string out;
  char line[256];
  for (const RobotTrack& t : r.tracks) {
    const AlignmentTrack& a = t.alignment;
    if (a.aligned_s) {
      std::snprintf(line, sizeof line,
                    "  %s: aligned at %.1f s%s, error %.3f m %.2f deg, %d estimate%s, %d wrong, "
                    "%d undone\n",
                    t.name.c_str(), *a.aligned_s, a.aligned_at_end ? "" : " (not at the end)",
                    a.error_m, a.error_rad * 180.0 / std::numbers::pi, a.revisions,
                    a.revisions == 1 ? "" : "s", a.wrong, a.undone);
    } else {
      std::snprintf(line, sizeof line, "  %s: never aligned\n", t.name.c_str());
    }
    out += line;
  }
  return out;
}

}  // namespace vorex
