#pragma once
// One robot's session with vorexd, typed: the messages of proto/vorex.proto over a RobotLink
// (TCP or DDS), in the order proto/README.md gives: Hello -> Welcome, then observations, goal
// requests (each answered by one Goal) and outcomes, then Bye.
//
// Errors: an Error from the server is thrown as ServerError (its code and message), a link
// failure as LinkError, no answer within the timeout as LinkError too, the server's Bye as
// SessionEnded (a LinkError). Two errors leave the
// session open: RATE_LIMITED (the request was dropped; ask again later) and
// STORAGE_UNAVAILABLE (the server could not store its answer yet). Hello and AwaitGoal answer
// STORAGE_UNAVAILABLE themselves: they send the Hello or the goal request again after a pause
// (0.1 s, doubling up to 2 s) until the timeout, so a database that is briefly locked or full
// delays a robot instead of ending its session.

#include <chrono>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "client/robot_link.h"
#include "core/goal_status.h"
#include "core/laser_scan.h"
#include "core/pose.h"
#include "proto/convert.h"

namespace vorex {

class ServerError : public std::runtime_error {
 public:
  ServerError(wire::Error::Code code, const std::string& message)
      : std::runtime_error(std::string(wire::Error::Code_Name(code)) + ": " + message),
        code(code) {}
  wire::Error::Code code;
};

class RobotClient {
 public:
  explicit RobotClient(std::unique_ptr<RobotLink> link,
                       std::chrono::milliseconds timeout = std::chrono::seconds(60));

  // Registers; returns the Welcome. Throws ServerError (e.g. BAD_TOKEN) or LinkError.
  wire::WelcomeInfo Hello(const wire::HelloInfo& hello);
  void Observe(double stamp_s, const Pose2& pose, const LaserScan& scan);
  // Sends a GoalRequest; AwaitGoal then waits for its Goal. RequestGoal does both.
  void SendGoalRequest(double stamp_s);
  wire::GoalInfo AwaitGoal();
  wire::GoalInfo RequestGoal(double stamp_s);
  void ReportOutcome(GoalStatus status, double stamp_s);
  void Report(wire::EpisodeReport report);  // robot_id is filled in
  // Says Bye and closes the link. Never throws.
  void Bye(const std::string& reason);

  // Where the session logs what a robot operator wants to see (one line each, no newline):
  // every Goal without a target, with its reason ("robot 3: goal step 12 has no target:
  // no_frontier"), except a PAUSED or OUT_OF_SERVICE one that repeats the Goal before it (an
  // operator's pause is polled). Default: nowhere.
  void SetLog(std::function<void(const std::string&)> log) { log_ = std::move(log); }

  RobotId robot_id() const { return robot_id_; }
  const wire::WelcomeInfo& welcome() const { return welcome_; }
  RobotLink& link() { return *link_; }
  // An odom robot's (Hello without start pose) latest MapAlignment from the server, received
  // while waiting for other messages; nullopt before the first.
  const std::optional<wire::MapAlignmentInfo>& alignment() const { return alignment_; }

 private:
  // The next message, or LinkError after the timeout; an Error becomes ServerError, a Bye
  // from the server a LinkError saying why.
  wire::ServerMessage Next(const char* waiting_for);
  // Next, but on STORAGE_UNAVAILABLE it calls "again" after a pause and waits once more, until
  // the timeout has passed since the first try; then the ServerError is thrown.
  wire::ServerMessage NextRetryingStorage(const char* waiting_for,
                                          const std::function<void()>& again);

  std::unique_ptr<RobotLink> link_;
  std::chrono::milliseconds timeout_;
  RobotId robot_id_{-1};
  wire::WelcomeInfo welcome_;
  double last_request_stamp_s_ = 0.0;  // what AwaitGoal sends again on STORAGE_UNAVAILABLE
  std::function<void(const std::string&)> log_;
  NoTargetReason last_no_target_ = NoTargetReason::kNone;  // of the last Goal received
  std::optional<wire::MapAlignmentInfo> alignment_;
};

}  // namespace vorex
