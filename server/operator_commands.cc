// DecisionHub's operator side (protocol version 2): OperatorHello, OperatorCommand,
// StatusRequest, and the FleetEvent stream. The contract is in server/decision_hub.h and
// proto/vorex.proto; this file only carries it out.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <string>

#include "core/coverage.h"
#include "proto/framing.h"
#include "server/decision_hub.h"

namespace vorex {
namespace {

using wire::Error;

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// [m] A robot this close to its start pose is home (the robots' goal tolerance,
// TargetGuard::min_distance).
constexpr double kHomeTolerance = 0.3;
// Home goals a robot is given before it is answered no target (it cannot get home).
constexpr int kMaxHomeAttempts = 3;

std::string_view ActionName(wire::OperatorCommand::Action action) {
  switch (action) {
    case wire::OperatorCommand::PAUSE:
      return "pause";
    case wire::OperatorCommand::RESUME:
      return "resume";
    case wire::OperatorCommand::STOP:
      return "stop";
    case wire::OperatorCommand::RETURN_HOME:
      return "return home";
    case wire::OperatorCommand::RETIRE:
      return "retire";
    case wire::OperatorCommand::RESTORE:
      return "restore";
    case wire::OperatorCommand::SET_TARGET_COVERAGE:
      return "set target coverage";
    default:
      return "?";
  }
}

HubError BadCommand(const std::string& message) { return HubError(Error::BAD_COMMAND, message); }

}  // namespace

bool DecisionHub::HasWatchers() const {
  for (const auto& [id, s] : sessions_) {
    if (s.watching && !s.closing) return true;
  }
  return false;
}

void DecisionHub::Emit(wire::FleetEvent event) {
  if (episode_) {
    // The robot's own stamp where the event has one (a goal's outcome), else the episode's latest.
    if (event.stamp_s() == 0.0) event.set_stamp_s(episode_->last_stamp_s);
    if (episode_->stored) event.set_episode_id(static_cast<uint64_t>(episode_->stored->value));
  }
  wire::ServerMessage message;
  *message.mutable_event() = std::move(event);
  // Collected first: a Send may close its transport and so erase its session.
  std::vector<std::shared_ptr<SessionSink>> sinks;
  for (const auto& [id, s] : sessions_) {
    if (s.watching && !s.closing) sinks.push_back(s.sink);
  }
  for (const auto& sink : sinks) sink->Send(message);
}

void DecisionHub::OnOperatorHello(Session& session, const wire::OperatorHello& hello) {
  if (session.robot || session.is_operator) {
    throw HubError(Error::ALREADY_REGISTERED, "this session already said hello");
  }
  if (RefusedByAuthBackoff(session)) return;
  if (hello.protocol_version() != wire::kProtocolVersion) {
    throw HubError(Error::BAD_VALUE, "operator_hello.protocol_version: version " +
                                         std::to_string(hello.protocol_version()) +
                                         " is not supported (operators speak version " +
                                         std::to_string(wire::kProtocolVersion) + ")");
  }
  if (const auto certificate = session.sink->PeerCertificate()) {
    if (certificate->role != "operator") {
      NoteAuthFailure(session);
      throw HubError(Error::BAD_TOKEN, "this connection's certificate (CN=" + certificate->name +
                                           ", OU=" + certificate->role + ") is not an operator's");
    }
  } else if (config_.operator_token.empty()) {
    if (!session.sink->IsLoopback()) {
      NoteAuthFailure(session);
      throw HubError(Error::BAD_TOKEN,
                     "this server has no operator token and admits only loopback operators");
    }
  } else if (!ConstantTimeEquals(hello.operator_token(), config_.operator_token)) {
    NoteAuthFailure(session);
    throw HubError(Error::BAD_TOKEN, hello.operator_token().empty()
                                         ? "operator_hello.operator_token: missing"
                                         : "operator_hello.operator_token: wrong token");
  }
  auth_failures_.erase(session.sink->PeerAddress());
  session.is_operator = true;
  session.watching = hello.watch();
  wire::ServerMessage reply;
  wire::OperatorWelcome* welcome = reply.mutable_operator_welcome();
  welcome->set_protocol_version(wire::kProtocolVersion);
  welcome->set_run_id(run_ ? static_cast<uint64_t>(run_->value) : 0);
  welcome->set_strategy(config_.strategy);
  spdlog::info("operator \"{}\" connected ({}){}", hello.client_name(), session.sink->Describe(),
               hello.watch() ? ", watching" : "");
  session.sink->Send(reply);
}

void DecisionHub::OnStatusRequest(Session& session, const wire::StatusRequest& request) {
  if (!session.is_operator) {
    throw HubError(Error::NOT_REGISTERED, "status_request: say operator_hello first");
  }
  wire::ServerMessage reply;
  *reply.mutable_status() = Status();
  reply.mutable_status()->set_request_id(request.request_id());
  session.sink->Send(reply);
}

void DecisionHub::OnCommand(Session& session, const wire::OperatorCommand& command) {
  if (!session.is_operator) {
    throw HubError(Error::NOT_REGISTERED, "command: say operator_hello first");
  }
  const std::shared_ptr<SessionSink> sink = session.sink;  // Execute may erase "session"
  const std::string name(ActionName(command.action()));
  wire::ServerMessage reply;
  try {
    const std::string done = Execute(command);
    CheckpointSafely("after an operator's command");
    spdlog::info("operator {}: {}: {}", sink->Describe(), name, done);
    reply.mutable_command_ack()->set_request_id(command.request_id());
    reply.mutable_command_ack()->set_message(done);
  } catch (const HubError& e) {
    // Answered, the session kept: BAD_COMMAND never closes it.
    spdlog::warn("operator {}: {}: refused: {}", sink->Describe(), name, e.what());
    reply = wire::MakeError(e.code, e.what());
    reply.mutable_error()->set_request_id(command.request_id());
  }
  sink->Send(reply);
}

std::string DecisionHub::Execute(const wire::OperatorCommand& command) {
  using Action = wire::OperatorCommand;
  const Action::Action action = command.action();
  if (action == Action::ACTION_UNSPECIFIED || !Action::Action_IsValid(action)) {
    throw BadCommand("command.action: " +
                     (action == Action::ACTION_UNSPECIFIED
                          ? std::string("missing")
                          : "unknown value " + std::to_string(static_cast<int>(action))));
  }
  if (action == Action::SET_TARGET_COVERAGE) {
    const double x = command.target_coverage();
    if (!std::isfinite(x) || x <= 0.0 || x > 1.0) {
      throw BadCommand(fmt::format(
          "command.target_coverage: {:g} is not a coverage in (0, 1] (0.9 is 90 %)", x));
    }
  }
  if (!episode_) throw BadCommand("no episode is open: the next robot to say hello starts one");
  Episode& episode = *episode_;
  const std::string label = "episode " + EpisodeLabel(episode);
  if (episode.stopped && action != Action::STOP) {
    throw BadCommand(label + " was stopped; its robots are leaving");
  }
  // The robots of the episode that are still in it, by id.
  std::vector<RobotId> present;
  for (const auto& [id, r] : episode.robots) {
    if (r.active) present.push_back(id);
  }
  const auto event_of = [](wire::FleetEvent::Kind kind) {
    wire::FleetEvent event;
    event.set_kind(kind);
    return event;
  };

  switch (action) {
    case Action::PAUSE: {
      if (episode.paused) return label + " is paused already";
      episode.paused = true;
      Emit(event_of(wire::FleetEvent::PAUSED));
      for (RobotId id : present)
        AnswerPendingWith(id, episode.robots.at(id), NoTargetReason::kPaused);
      return label + " paused";
    }
    case Action::RESUME: {
      if (!episode.paused) return label + " is not paused";
      episode.paused = false;
      Emit(event_of(wire::FleetEvent::RESUMED));
      if (config_.schedule == HubSchedule::kSync) TryRound();
      return label + " resumed";
    }
    case Action::STOP: {
      if (episode.stopped) return label + " is stopped already";
      // Every robot's answer from now on is "stopped": stored once each, before the end (a
      // stored episode takes no more decisions).
      for (RobotId id : present) {
        const EpisodeRobot& r = episode.robots.at(id);
        if (r.last_no_target != NoTargetReason::kStopped) {
          StoreNoTarget(id, r, NoTargetReason::kStopped,
                        r.pending_request.value_or(episode.last_stamp_s));
        }
      }
      StoreEnd(EpisodeStatus::kStopped);
      episode.stopped = true;
      episode.paused = false;
      episode.homing = false;
      Emit(event_of(wire::FleetEvent::STOPPED));
      wire::FleetEvent ended = event_of(wire::FleetEvent::EPISODE_ENDED);
      ended.set_step(static_cast<uint32_t>(episode.coordinator->step()));
      ended.set_known_share(KnownShare(episode.coordinator->merged_map()));
      ended.set_end_reason(std::string(ToString(EpisodeStatus::kStopped)));
      Emit(std::move(ended));
      for (RobotId id : present) {
        AnswerPendingWith(id, episode.robots.at(id), NoTargetReason::kStopped);
      }
      return label + " stopped";
    }
    case Action::RETURN_HOME: {
      if (episode.homing) return label + " is returning home already";
      BeginReturnHome(std::nullopt);
      return label + " returning home";
    }
    case Action::RETIRE:
    case Action::RESTORE: {
      const std::string& who = command.robot();
      std::optional<RobotId> found;
      std::string names;
      for (RobotId id : present) {
        const EpisodeRobot& r = episode.robots.at(id);
        if (r.name == who || ToString(id) == who) found = id;
        names += (names.empty() ? "" : ", ") + r.name;
      }
      if (who.empty()) throw BadCommand("command.robot: missing (the robot's name or id)");
      if (!found) {
        throw BadCommand("command.robot: no robot \"" + who + "\" in " + label +
                         (names.empty() ? " (it has no robots)" : " (its robots: " + names + ")"));
      }
      EpisodeRobot& r = episode.robots.at(*found);
      const bool retire = action == Action::RETIRE;
      const std::string robot_label = "robot " + ToString(*found) + " \"" + r.name + "\"";
      if (r.in_service != retire) {
        return robot_label + (retire ? " is out of service already" : " is in service already");
      }
      r.in_service = !retire;
      // (A disconnected robot stays out of every decision until it is back.)
      if (r.connected) episode.coordinator->SetInService(*found, !retire);
      wire::FleetEvent event =
          event_of(retire ? wire::FleetEvent::ROBOT_RETIRED : wire::FleetEvent::ROBOT_RESTORED);
      event.set_robot_id(static_cast<uint32_t>(found->value));
      event.set_robot_name(r.name);
      Emit(std::move(event));
      if (retire) {
        AnswerPendingWith(*found, r, NoTargetReason::kOutOfService);
        // The round may have waited for this robot only.
        if (config_.schedule == HubSchedule::kSync) TryRound();
      }
      return robot_label + (retire ? " out of service" : " back in service");
    }
    case Action::SET_TARGET_COVERAGE: {
      const double x = command.target_coverage();
      episode.coordinator->SetDoneKnownShare(x);
      wire::FleetEvent event = event_of(wire::FleetEvent::TARGET_COVERAGE_SET);
      event.set_known_share(x);
      Emit(std::move(event));
      return fmt::format("{}: target coverage {:g} (known share of the merged map)", label, x);
    }
    default:
      break;
  }
  throw BadCommand("command.action: unknown value " + std::to_string(static_cast<int>(action)));
}

void DecisionHub::BeginReturnHome(std::optional<EpisodeStatus> cause) {
  Episode& episode = *episode_;
  episode.homing = true;
  episode.home_cause = cause;
  episode.paused = false;
  for (auto& [id, r] : episode.robots) {
    r.home = EpisodeRobot::Home::kNotAsked;
    r.home_attempts = 0;
  }
  wire::FleetEvent event;
  event.set_kind(wire::FleetEvent::RETURNING_HOME);
  if (cause) {
    event.set_detail("exploration ended (" + std::string(ToString(*cause)) + "): --return-home");
  }
  Emit(std::move(event));
  std::vector<RobotId> waiting;
  for (const auto& [id, r] : episode.robots) {
    if (r.active && r.pending_request) waiting.push_back(id);
  }
  for (RobotId id : waiting) {
    EpisodeRobot& r = episode.robots.at(id);
    const double stamp = *r.pending_request;
    r.pending_request.reset();
    AnswerForOperator(id, r, stamp);
  }
}

void DecisionHub::SendNoTarget(RobotId id, EpisodeRobot& robot, NoTargetReason reason,
                               double stamp_s) {
  robot.pending_request.reset();
  robot.current_goal.reset();
  const bool changed = robot.last_no_target != reason;
  robot.last_no_target = reason;
  Episode& episode = *episode_;
  episode.last_stamp_s = std::max(episode.last_stamp_s, stamp_s);
  // (A stopped episode's answers were stored at the stop, before its end.)
  if (changed && !episode.stopped) StoreNoTarget(id, robot, reason, stamp_s);
  wire::GoalInfo goal;
  goal.robot = id;
  goal.step = 0;  // no decision was made
  goal.no_target = reason;
  if (changed && HasWatchers()) {  // once per change, not for every poll of a paused robot
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::GOAL_GIVEN);
    event.set_robot_id(static_cast<uint32_t>(id.value));
    event.set_robot_name(robot.name);
    event.set_no_target_reason(wire::ToWire(reason));
    Emit(std::move(event));
  }
  const auto session = sessions_.find(robot.session);
  if (session == sessions_.end() || session->second.closing) return;
  wire::ServerMessage message;
  *message.mutable_goal() = wire::ToWire(goal);
  session->second.sink->Send(message);
}

void DecisionHub::StoreNoTarget(RobotId id, const EpisodeRobot& robot, NoTargetReason reason,
                                double stamp_s) {
  const Episode& episode = *episode_;
  if (!episode.stored || !robot.stored) return;
  // Not owed: a refused write loses this row, never the answer (a pause must work on a locked
  // database too).
  NewDecision row;
  row.episode = *episode.stored;
  row.robot_index = id.value;
  row.step = 0;
  row.stamp_s = stamp_s;
  row.pose = episode.coordinator->robot_pose(id);
  row.no_target = reason;
  StoreSafely("record the " + std::string(ToString(reason)) + " answer of robot " + ToString(id) +
                  " of episode " + EpisodeLabel(episode),
              [&] { store_->RecordDecision(row); });
}

void DecisionHub::AnswerPendingWith(RobotId id, EpisodeRobot& robot, NoTargetReason reason) {
  if (robot.pending_request) SendNoTarget(id, robot, reason, *robot.pending_request);
}

bool DecisionHub::AnswerForOperator(RobotId id, EpisodeRobot& robot, double stamp_s) {
  Episode& episode = *episode_;
  const auto apply_pending = [&] {
    // No sync round runs meanwhile: what the robots saw is merged now, so that their queues
    // stay bounded and a home goal starts from the latest pose.
    if (config_.schedule == HubSchedule::kSync) ApplyPending();
  };
  if (episode.stopped) {
    SendNoTarget(id, robot, NoTargetReason::kStopped, stamp_s);
    return true;
  }
  if (episode.paused) {
    apply_pending();
    SendNoTarget(id, robot, NoTargetReason::kPaused, stamp_s);
    return true;
  }
  if (!robot.in_service) {
    SendNoTarget(id, robot, NoTargetReason::kOutOfService, stamp_s);
    return true;
  }
  if (!episode.homing) return false;
  apply_pending();
  // Home and where the robot is, in the frame it reports its poses in: map, or for an odom
  // robot its own odom frame, whose origin need not be where it started.
  const std::optional<Coordinator::OdomPoses> odom = episode.coordinator->odom_poses(id);
  const Pose2 home = odom ? odom->start : robot.start_pose;
  const Pose2 pose = odom ? odom->latest : episode.coordinator->robot_pose(id);
  if (robot.home != EpisodeRobot::Home::kHome &&
      Distance(pose.position(), home.position()) <= kHomeTolerance) {
    robot.home = EpisodeRobot::Home::kHome;
  }
  if (robot.home == EpisodeRobot::Home::kHome) {
    SendNoTarget(id, robot, NoTargetReason::kReturnedHome, stamp_s);
    return true;
  }
  if (robot.home_attempts >= kMaxHomeAttempts) {
    spdlog::warn("robot {} \"{}\" did not get home in {} tries; no target for it", id.value,
                 robot.name, kMaxHomeAttempts);
    SendNoTarget(id, robot, NoTargetReason::kNoFrontier, stamp_s);
    return true;
  }
  ++robot.home_attempts;
  robot.home = EpisodeRobot::Home::kDriving;
  // A decision like the strategy's, stored before it is sent: the start pose as the target,
  // in map; for an odom robot not aligned yet in its odom frame, as its other goals are.
  const OdomAlignment alignment = odom ? episode.coordinator->alignment(id) : OdomAlignment{};
  const bool in_odom = odom && !alignment.aligned;
  const Pose2 target = odom && alignment.aligned ? Compose(alignment.map_from_odom, home) : home;
  DecisionRecord record;
  record.robot = id;
  record.target = target.position();
  record.pose = in_odom ? pose : episode.coordinator->robot_pose(id);
  record.frame = in_odom ? GoalFrame::kOdom : GoalFrame::kMap;
  wire::GoalInfo goal;
  goal.robot = id;
  goal.step = ++robot.goals_answered;
  goal.target = target;
  if (odom) {
    goal.frame = in_odom ? GoalFrame::kOdom : GoalFrame::kMap;
    goal.odom_target = home;
  }
  robot.pending_request.reset();
  robot.last_goal_empty = false;
  robot.current_goal = target;
  robot.last_no_target = NoTargetReason::kNone;
  episode.last_stamp_s = std::max(episode.last_stamp_s, stamp_s);
  NewDecision decision = ToNewDecision(episode.stored.value_or(EpisodeId{}), goal.step, stamp_s,
                                       record, episode.coordinator->merged_map().geometry());
  if (HasWatchers()) {
    wire::FleetEvent event;
    event.set_kind(wire::FleetEvent::GOAL_GIVEN);
    event.set_robot_id(static_cast<uint32_t>(id.value));
    event.set_robot_name(robot.name);
    event.set_step(static_cast<uint32_t>(goal.step));
    *event.mutable_goal() = wire::ToWire(target);
    event.set_detail(in_odom ? "home (odom frame)" : "home");
    Emit(std::move(event));
  }
  const WriteBatch batch(*this);
  Deliver({{id, EpisodeRobot::Unsent{std::move(decision), std::move(goal)}}}, {stamp_s});
  return true;
}

void DecisionHub::StoreEnd(EpisodeStatus status) {
  Episode& episode = *episode_;
  if (!episode.stored) return;
  EpisodeTotals totals = TotalsOf(episode);
  totals.status = status;
  StoreOrOwe(
      "the end of episode " + EpisodeLabel(episode) + " (" + std::string(ToString(status)) + ")",
      [this, id = *episode.stored, step = episode.coordinator->step(),
       map = episode.coordinator->merged_map().ToOccupancyGrid(), totals] {
        Transaction transaction(store_->database());
        store_->SaveMapSnapshot(id, step, map);
        store_->EndEpisode(id, totals);
        transaction.Commit();
      });
}

wire::FleetStatus DecisionHub::Status() const {
  wire::FleetStatus status;
  status.set_run_id(run_ ? static_cast<uint64_t>(run_->value) : 0);
  status.set_strategy(config_.strategy);
  int operators = 0;
  for (const auto& [id, s] : sessions_) operators += s.is_operator && !s.closing ? 1 : 0;
  status.set_operators(static_cast<uint32_t>(operators));
  if (!episode_) {
    status.set_state(wire::FleetStatus::NO_EPISODE);
    return status;
  }
  const Episode& episode = *episode_;
  const Coordinator& coordinator = *episode.coordinator;
  status.set_state(episode.stopped  ? wire::FleetStatus::STOPPED
                   : episode.paused ? wire::FleetStatus::PAUSED
                   : episode.homing ? wire::FleetStatus::RETURNING_HOME
                                    : wire::FleetStatus::RUNNING);
  if (episode.stored) status.set_episode_id(static_cast<uint64_t>(episode.stored->value));
  status.set_step(static_cast<uint32_t>(coordinator.step()));
  status.set_rounds(static_cast<uint32_t>(episode.rounds));
  status.set_known_share(KnownShare(coordinator.merged_map()));
  status.set_target_coverage(coordinator.done_known_share().value_or(0.0));
  const auto now = clock_();
  for (const auto& [id, r] : episode.robots) {
    wire::RobotStatus* robot = status.add_robots();
    robot->set_robot_id(static_cast<uint32_t>(id.value));
    robot->set_name(r.name);
    *robot->mutable_pose() = wire::ToWire(coordinator.robot_pose(id));
    using State = wire::RobotStatus;
    State::State state = State::IDLE;
    if (!r.active) {
      state = State::LEFT;
    } else if (!r.connected) {
      state = State::DISCONNECTED;
    } else if (!r.in_service) {
      state = State::OUT_OF_SERVICE;
    } else if (episode.homing && r.home == EpisodeRobot::Home::kHome) {
      state = State::HOME;
    } else if (r.pending_request) {
      state = State::WAITING;
    } else if (r.current_goal) {
      state = episode.homing && r.home == EpisodeRobot::Home::kDriving ? State::RETURNING_HOME
                                                                       : State::DRIVING;
    }
    robot->set_state(state);
    if (r.current_goal) *robot->mutable_goal() = wire::ToWire(*r.current_goal);
    robot->set_no_target_reason(wire::ToWire(r.last_no_target));
    robot->set_since_last_message_s(Seconds(now - r.last_heard));
    robot->set_goals(static_cast<uint32_t>(r.goals_answered));
  }
  return status;
}

}  // namespace vorex
