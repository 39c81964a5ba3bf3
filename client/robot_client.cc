#include "client/robot_client.h"

#include <algorithm>
#include <cstdio>
#include <thread>

namespace vorex {

RobotClient::RobotClient(std::unique_ptr<RobotLink> link, std::chrono::milliseconds timeout)
    : link_(std::move(link)), timeout_(timeout) {}

wire::ServerMessage RobotClient::Next(const char* waiting_for) {
  std::optional<wire::ServerMessage> message = link_->Receive(timeout_);
  // A MapAlignment (an odom robot's, version 2) may come at any time: kept, and the wait goes on.
  while (message && message->has_alignment()) {
    wire::Decoded<wire::MapAlignmentInfo> alignment = wire::FromWire(message->alignment());
    if (!alignment.ok()) {
      throw LinkError(link_->Describe() + ": bad alignment: " + alignment.error().ToString());
    }
    if (log_) {
      const OdomAlignment& a = alignment.value().alignment;
      char line[200];
      std::snprintf(line, sizeof line,
                    ": map -> odom %s (%.3f m, %.3f m, %.3f rad), score %.3f, revision %d: ",
                    a.aligned ? "aligned" : "not aligned", a.map_from_odom.x, a.map_from_odom.y,
                    a.map_from_odom.yaw, a.score, a.revision);
      log_("robot " + ToString(robot_id_) + line + alignment.value().reason);
    }
    alignment_ = std::move(alignment).value();
    message = link_->Receive(timeout_);
  }
  if (!message) {
    throw LinkError(link_->Describe() + ": no " + waiting_for + " within " +
                    std::to_string(timeout_.count()) + " ms");
  }
  if (message->has_error()) throw ServerError(message->error().code(), message->error().message());
  if (message->has_bye()) {
    throw SessionEnded(link_->Describe() +
                       ": the server ended the session: " + message->bye().reason());
  }
  return std::move(*message);
}

wire::ServerMessage RobotClient::NextRetryingStorage(const char* waiting_for,
                                                     const std::function<void()>& again) {
  const auto give_up = std::chrono::steady_clock::now() + timeout_;
  std::chrono::milliseconds pause(100);
  for (;;) {
    try {
      return Next(waiting_for);
    } catch (const ServerError& e) {
      if (e.code != wire::Error::STORAGE_UNAVAILABLE ||
          std::chrono::steady_clock::now() + pause >= give_up) {
        throw;
      }
    }
    std::this_thread::sleep_for(pause);
    pause = std::min<std::chrono::milliseconds>(pause * 2, std::chrono::seconds(2));
    again();
  }
}

wire::WelcomeInfo RobotClient::Hello(const wire::HelloInfo& hello) {
  wire::ClientMessage message;
  *message.mutable_hello() = wire::ToWire(hello);
  link_->Send(message);
  const wire::ServerMessage reply = NextRetryingStorage("welcome", [&] { link_->Send(message); });
  if (!reply.has_welcome()) throw LinkError(link_->Describe() + ": expected a welcome");
  wire::Decoded<wire::WelcomeInfo> welcome = wire::FromWire(reply.welcome());
  if (!welcome.ok()) {
    throw LinkError(link_->Describe() + ": bad welcome: " + welcome.error().ToString());
  }
  welcome_ = std::move(welcome).value();
  robot_id_ = welcome_.robot;
  return welcome_;
}

void RobotClient::Observe(double stamp_s, const Pose2& pose, const LaserScan& scan) {
  wire::ClientMessage message;
  *message.mutable_observation() =
      wire::ToWire(wire::ObservationInfo{robot_id_, stamp_s, pose, scan});
  link_->Send(message);
}

void RobotClient::SendGoalRequest(double stamp_s) {
  last_request_stamp_s_ = stamp_s;
  wire::ClientMessage message;
  *message.mutable_goal_request() = wire::ToWire(wire::GoalRequestInfo{robot_id_, stamp_s});
  link_->Send(message);
}

wire::GoalInfo RobotClient::AwaitGoal() {
  const wire::ServerMessage reply =
      NextRetryingStorage("goal", [&] { SendGoalRequest(last_request_stamp_s_); });
  if (!reply.has_goal()) throw LinkError(link_->Describe() + ": expected a goal");
  wire::Decoded<wire::GoalInfo> goal = wire::FromWire(reply.goal());
  if (!goal.ok()) throw LinkError(link_->Describe() + ": bad goal: " + goal.error().ToString());
  // An operator's pause or retirement is polled: said once, not at every poll.
  const NoTargetReason reason =
      goal.value().target ? NoTargetReason::kNone : goal.value().no_target;
  const bool polled = reason == NoTargetReason::kPaused || reason == NoTargetReason::kOutOfService;
  const bool repeated = polled && reason == last_no_target_;
  last_no_target_ = reason;
  if (log_ && !goal.value().target && !repeated) {
    log_("robot " + ToString(goal.value().robot) + ": goal step " +
         std::to_string(goal.value().step) +
         " has no target: " + std::string(ToString(goal.value().no_target)));
  }
  return std::move(goal).value();
}

wire::GoalInfo RobotClient::RequestGoal(double stamp_s) {
  SendGoalRequest(stamp_s);
  return AwaitGoal();
}

void RobotClient::ReportOutcome(GoalStatus status, double stamp_s) {
  wire::ClientMessage message;
  *message.mutable_goal_outcome() = wire::ToWire(wire::OutcomeInfo{robot_id_, status, stamp_s});
  link_->Send(message);
}

void RobotClient::Report(wire::EpisodeReport report) {
  report.set_robot_id(static_cast<uint32_t>(robot_id_.value));
  wire::ClientMessage message;
  *message.mutable_report() = std::move(report);
  link_->Send(message);
}

void RobotClient::Bye(const std::string& reason) {
  try {
    wire::ClientMessage message;
    message.mutable_bye()->set_reason(reason);
    link_->Send(message);
  } catch (const LinkError&) {
    // already gone
  }
  link_->Close();
}

}  // namespace vorex
