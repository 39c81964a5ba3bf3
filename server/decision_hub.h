#pragma once
// DecisionHub: the FleetHub of vorexd. It admits robots (fleet token, limits), checks every
// message with proto/convert.h, keeps one Coordinator per episode, answers goal requests,
// drops robots that go silent, and writes everything to the RunStore as it happens: a goal is
// stored before it is sent, so a kill -9 never loses an answered decision.
//
// Episodes: the first robot admitted while no episode is open starts one (a fresh merged map
// and strategy, seeded with its Hello.episode_seed, sized by its Hello.map_hint); the episode
// ends when its last robot leaves (Bye, closed connection, silence). Robots that arrive while
// an episode is open join it.
//
// Schedules:
// - sync: a decision round starts once every robot of the episode has asked for a goal (and,
//   for the first round, once Hello.fleet_size robots have joined). The observations and
//   outcomes that arrived since the last round are applied to the coordinator first, in the
//   order (stamp, observations before outcomes, robot id) — the order the in-process episode
//   runner calls the coordinator in — so a simulated fleet over the wire gets exactly the
//   decisions `vorex sim` makes, whatever order the transports delivered its robots' messages
//   in. A robot that leaves no longer holds the round up.
// - async: each request is answered at once, each observation applied as it arrives.
//
// Threading: one thread (see server/fleet_hub.h). Time: wall-clock, from "clock".

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/grid_geometry.h"
#include "proto/convert.h"
#include "server/coordinator.h"
#include "server/fleet_hub.h"
#include "storage/run_store.h"

namespace vorex {

enum class HubSchedule { kSync, kAsync };

// A message the hub refuses, with the code it answers with.
class HubError : public std::runtime_error {
 public:
  HubError(wire::Error::Code code, const std::string& message)
      : std::runtime_error(message), code(code) {}
  wire::Error::Code code;
};

struct HubConfig {
  std::string strategy = "cost";  // MakeStrategy name
  std::string policy;             // StrategyOptions::policy
  uint64_t seed = 0;              // the strategy's seed when a fleet states none
  HubSchedule schedule = HubSchedule::kSync;
  // The fleet's shared secret. Empty: only loopback peers are admitted (with any token).
  std::string fleet_token;
  int max_robots = 64;  // per episode
  // The merged map of an episode whose first robot proposes none, and the most cells a
  // proposed map may have.
  GridGeometry default_map = GridGeometry(0.05, {-25.0, -25.0}, {1000, 1000});
  int64_t max_map_cells = 16'000'000;
  uint32_t max_frame_bytes = 64 * 1024;  // [bytes], stated in Welcome (the transport enforces it)
  double silence_timeout_s = 30.0;       // [s] a robot silent this long is dropped
  double hello_timeout_s = 10.0;         // [s] a session that has not said Hello by then is closed
  // Goal requests per robot and second (a token bucket holding "goal_request_burst").
  double max_goal_requests_per_s = 100.0;
  double goal_request_burst = 20.0;
  // Store a merged-map snapshot every this many rounds (and at the episode's end); 0: only at
  // the end.
  int snapshot_every_steps = 0;
};

class DecisionHub final : public FleetHub {
 public:
  using Clock = std::function<std::chrono::steady_clock::time_point()>;

  // "store" may be null (nothing is stored; run id 0 in Welcome); otherwise "run" is the run
  // the episodes belong to. Throws std::invalid_argument for an unknown strategy.
  DecisionHub(HubConfig config, RunStore* store, std::optional<RunId> run, Clock clock = {});
  ~DecisionHub() override;

  SessionId Open(std::shared_ptr<SessionSink> sink) override;
  void Receive(SessionId session, const wire::ClientMessage& message) override;
  void Reject(SessionId session, wire::Error::Code code, const std::string& message) override;
  void Closed(SessionId session) override;
  void SetMapListener(MapListener listener) override;

  // Closes the sessions that have been silent too long (Error.TIMEOUT). Call every second or so.
  void CheckTimeouts();
  // Tells every session the server is stopping (Bye) and closes it; the open episode, if any,
  // is stored as interrupted. Later Opens are refused.
  void Shutdown(const std::string& reason);

  int session_count() const { return static_cast<int>(sessions_.size()); }
  int episode_count() const { return episodes_started_; }
  // Robots in the open episode (0 when none is open).
  int robot_count() const;

 private:
  struct Session {
    std::shared_ptr<SessionSink> sink;
    std::chrono::steady_clock::time_point opened, last_heard;
    std::optional<RobotId> robot;
    double request_tokens = 0.0;
    std::chrono::steady_clock::time_point tokens_at;
    bool closing = false;
  };
  struct PendingEvent {
    double stamp_s = 0.0;
    int kind = 0;  // 0 observation, 1 outcome: the in-process runner's order within a tick
    RobotId robot = 0;
    uint64_t seq = 0;
    wire::ObservationInfo observation;          // kind 0
    GoalStatus outcome = GoalStatus::kReached;  // kind 1
  };
  struct EpisodeRobot {
    SessionId session = 0;
    std::string name;
    int beams = 0;
    bool active = true;
    std::optional<double> pending_request;  // the stamp of its unanswered goal request
    std::optional<DecisionId> open_decision;
    bool last_goal_empty = false;
  };
  struct Episode {
    std::unique_ptr<Coordinator> coordinator;
    std::optional<EpisodeId> stored;
    uint32_t fleet_size = 0;
    std::map<RobotId, EpisodeRobot> robots;
    std::vector<PendingEvent> pending;
    uint64_t next_seq = 0;
    int rounds = 0;
    double last_stamp_s = 0.0;
    std::optional<wire::EpisodeReport> report;
  };

  void OnHello(SessionId id, Session& session, const wire::Hello& hello);
  void OnObservation(Session& session, const wire::Observation& observation);
  void OnGoalRequest(Session& session, const wire::GoalRequest& request);
  void OnOutcome(Session& session, const wire::GoalOutcome& outcome);
  void OnReport(Session& session, const wire::EpisodeReport& report);
  // Fails "session" with "code": Error sent, and closed unless the code keeps it open.
  void Fail(SessionId id, wire::Error::Code code, const std::string& message);
  // The robot of "session" (which must be registered), checking the id the peer quoted.
  EpisodeRobot* RobotOf(Session& session, uint32_t quoted_id, const char* field);
  void StartEpisode(const wire::HelloInfo& hello);
  void RobotLeaves(RobotId robot, const char* why);
  void EndEpisode(bool interrupted);
  void ApplyPending();
  void TryRound();
  void Decide(const std::vector<RobotId>& robots, double stamp_s);
  void StoreSafely(const char* what, const std::function<void()>& write);

  HubConfig config_;
  RunStore* store_;
  std::optional<RunId> run_;
  Clock clock_;
  MapListener map_listener_;
  std::map<SessionId, Session> sessions_;
  SessionId next_session_ = 1;
  std::optional<Episode> episode_;
  int episodes_started_ = 0;
  bool shut_down_ = false;
};

// Compares two secrets in time independent of where they differ (length still shows).
bool ConstantTimeEquals(std::string_view a, std::string_view b);

}  // namespace vorex
