// The hub's checkpoints of its open episode and their resumption after a restart (issue 12):
// the DecisionHub members declared under "Checkpoints" in server/decision_hub.h. The stored
// form is proto/episode_state.proto; storage/SCHEMA.md (episode_checkpoints) says when it is
// written.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <string>

#include "proto/episode_state.pb.h"
#include "server/decision_hub.h"

namespace vorex {
namespace {

constexpr uint32_t kStateFormat = 1;

std::vector<uint8_t> Bytes(const google::protobuf::MessageLite& message) {
  std::vector<uint8_t> bytes(message.ByteSizeLong());
  if (!message.SerializeToArray(bytes.data(), static_cast<int>(bytes.size()))) {
    throw std::runtime_error("checkpoint: cannot serialize " + message.GetTypeName());
  }
  return bytes;
}

}  // namespace

std::vector<uint8_t> DecisionHub::EncodeEpisodeState(const Episode& episode) const {
  state::EpisodeState out;
  out.set_format(kStateFormat);
  out.set_strategy(config_.strategy);
  out.set_policy(config_.policy);
  out.set_seed(episode.seed);
  *out.mutable_map() = wire::ToWire(episode.coordinator->merged_map().geometry());
  out.set_index(episode.index);
  out.set_fleet_size(episode.fleet_size);
  out.set_rounds(episode.rounds);
  out.set_out_of_time_rounds(episode.out_of_time_rounds);
  out.set_last_stamp_s(episode.last_stamp_s);
  out.set_paused(episode.paused);
  out.set_homing(episode.homing);
  if (episode.home_cause) out.set_home_cause(std::string(ToString(*episode.home_cause)));
  for (const auto& [id, r] : episode.robots) {
    state::HubRobot& robot = *out.add_robots();
    robot.set_id(static_cast<uint32_t>(id.value));
    robot.set_name(r.name);
    robot.set_beams(static_cast<uint32_t>(r.beams));
    *robot.mutable_spec() = wire::ToWire(r.spec);
    robot.set_active(r.active);
    robot.set_stored(r.stored);
    robot.set_goals_answered(r.goals_answered);
    *robot.mutable_start_pose() = wire::ToWire(r.start_pose);
    robot.set_in_service(r.in_service);
    robot.set_home(static_cast<int32_t>(r.home));
    robot.set_home_attempts(r.home_attempts);
    if (r.current_goal) *robot.mutable_current_goal() = wire::ToWire(*r.current_goal);
    robot.set_last_no_target(wire::ToWire(r.last_no_target));
    robot.set_last_goal_empty(r.last_goal_empty);
    robot.set_open_decision(r.open_decision ? r.open_decision->value : 0);
    if (r.last_goal) {
      *robot.mutable_last_goal() = wire::ToWire(r.last_goal->goal);
      robot.set_last_goal_request_stamp_s(r.last_goal->request_stamp_s);
    }
  }
  episode.coordinator->SaveState(*out.mutable_coordinator());
  return Bytes(out);
}

void DecisionHub::WriteCheckpoint(bool with_map) {
  const Episode& episode = *episode_;
  // Odom robots' own maps and scans are not in a checkpoint (proto/episode_state.proto): an
  // episode with any is not checkpointed, and a daemon restarted marks it interrupted.
  if (episode.coordinator->has_odom_robots()) return;
  const std::vector<uint8_t> state = EncodeEpisodeState(episode);
  if (!with_map) {
    store_->SaveEpisodeCheckpoint(*episode.stored, episode.rounds, state);
    return;
  }
  state::LogOddsCells cells;
  episode.coordinator->SaveMap(cells);
  const std::vector<uint8_t> map = Bytes(cells);
  store_->SaveEpisodeCheckpoint(*episode.stored, episode.rounds, state, map);
}

void DecisionHub::CheckpointSafely(const char* why) {
  if (!config_.checkpoint || !store_ || !episode_ || !episode_->stored || episode_->stopped) {
    return;
  }
  StoreSafely(fmt::format("the checkpoint of episode {} ({})", EpisodeLabel(*episode_), why),
              [&] { WriteCheckpoint(/*with_map=*/false); });
}

void DecisionHub::Resume(const ResumableEpisode& resumable, double grace_s) {
  if (episode_) throw std::logic_error("Resume: an episode is open");
  // Whatever happens, the run's next episode follows this one.
  episodes_started_ = std::max(episodes_started_, resumable.episode.index + 1);
  const EpisodeCheckpoint& checkpoint = resumable.checkpoint;
  state::EpisodeState saved;
  if (!saved.ParseFromArray(checkpoint.state.data(), static_cast<int>(checkpoint.state.size()))) {
    throw std::invalid_argument("the checkpoint's state is not an EpisodeState");
  }
  if (saved.format() != kStateFormat) {
    throw std::invalid_argument(
        fmt::format("the checkpoint's state has format {}, this vorexd reads {}", saved.format(),
                    kStateFormat));
  }
  if (saved.strategy() != config_.strategy || saved.policy() != config_.policy) {
    throw std::invalid_argument(fmt::format(
        "the checkpoint is of strategy \"{}\" (policy \"{}\"), this vorexd serves \"{}\" "
        "(policy \"{}\"); start it with the episode's strategy to resume it",
        saved.strategy(), saved.policy(), config_.strategy, config_.policy));
  }
  state::LogOddsCells cells;
  if (checkpoint.map_round &&
      !cells.ParseFromArray(checkpoint.map.data(), static_cast<int>(checkpoint.map.size()))) {
    throw std::invalid_argument("the checkpoint's map is not a LogOddsCells");
  }
  const GridGeometry map = wire::FromWire(saved.map(), "map").ValueOrThrow();
  if (map.cell_count() > config_.max_map_cells) {
    throw std::invalid_argument(fmt::format("map: {} cells, the server allows at most {}",
                                            map.cell_count(), config_.max_map_cells));
  }

  Episode episode;
  episode.coordinator = std::make_unique<Coordinator>(CoordinatorConfigFor(map, saved.seed()));
  episode.coordinator->RestoreState(saved.coordinator(), checkpoint.map_round ? &cells : nullptr);
  episode.stored = resumable.episode.id;
  episode.seed = saved.seed();
  episode.fleet_size = saved.fleet_size();
  episode.rounds = saved.rounds();
  episode.out_of_time_rounds = saved.out_of_time_rounds();
  episode.last_stamp_s = saved.last_stamp_s();
  episode.index = resumable.episode.index;
  episode.observations = ObservationRecorder(config_.recording);
  episode.paused = saved.paused();
  episode.homing = saved.homing();
  if (!saved.home_cause().empty()) {
    episode.home_cause = ParseEpisodeStatus(saved.home_cause());
    if (!episode.home_cause) {
      throw std::invalid_argument("home_cause: \"" + saved.home_cause() + "\" is no end reason");
    }
  }
  const auto now = clock_();
  episode.started_at = now;
  episode.resume_until = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(grace_s));
  int waiting = 0;
  for (const state::HubRobot& r : saved.robots()) {
    const RobotId id(static_cast<int>(r.id()));
    EpisodeRobot robot;
    robot.name = r.name();
    robot.beams = static_cast<int>(r.beams());
    robot.spec = wire::FromWire(r.spec(), "robots.spec").ValueOrThrow();
    robot.active = r.active();
    robot.stored = r.stored();
    robot.goals_answered = r.goals_answered();
    robot.start_pose = wire::FromWire(r.start_pose(), "robots.start_pose").ValueOrThrow();
    robot.in_service = r.in_service();
    if (r.home() < 0 || r.home() > static_cast<int>(EpisodeRobot::Home::kHome)) {
      throw std::invalid_argument("robots.home: " + std::to_string(r.home()));
    }
    robot.home = static_cast<EpisodeRobot::Home>(r.home());
    robot.home_attempts = r.home_attempts();
    if (r.has_current_goal()) {
      robot.current_goal = wire::FromWire(r.current_goal(), "robots.current_goal").ValueOrThrow();
    }
    robot.last_no_target = wire::FromWire(r.last_no_target()).value_or(NoTargetReason::kNone);
    robot.last_goal_empty = r.last_goal_empty();
    if (r.open_decision() != 0) robot.open_decision = DecisionId{r.open_decision()};
    if (r.has_last_goal()) {
      robot.last_goal = EpisodeRobot::SentGoal{wire::FromWire(r.last_goal()).ValueOrThrow(),
                                               r.last_goal_request_stamp_s()};
      robot.resend = robot.last_goal;
    }
    robot.connected = false;
    robot.session = 0;
    robot.disconnected_at = now;
    robot.drop_at = episode.resume_until;
    robot.last_heard = now;
    if (robot.active && robot.in_service) {
      episode.coordinator->SetInService(id, false);  // until it is back
    }
    if (robot.active) ++waiting;
    if (!episode.robots.emplace(id, std::move(robot)).second) {
      throw std::invalid_argument("robots: robot id " + std::to_string(r.id()) + " is repeated");
    }
  }
  if (waiting == 0) throw std::invalid_argument("the checkpoint's episode has no robot left");
  episode_ = std::move(episode);
  spdlog::info(
      "episode {} resumed from its checkpoint of round {} ({}; map of round {}): strategy {}, "
      "{} robots; waiting {:g} s for them to come back",
      EpisodeLabel(*episode_), checkpoint.round, checkpoint.saved_at,
      checkpoint.map_round ? std::to_string(*checkpoint.map_round) : "none", config_.strategy,
      waiting, grace_s);
}

}  // namespace vorex
