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
// Storage: a Goal is sent only once its decision is stored. When the database refuses the
// write (full, locked past the busy timeout, read-only), the robot is answered
// Error.STORAGE_UNAVAILABLE instead, its session stays open and the decision is kept: the
// robot's next GoalRequest retries the write and, once it succeeds, gets exactly that Goal
// (same step, same target; nothing is decided twice). A Hello that would start an episode the
// database cannot record is answered the same way (the session may say Hello again). Writes
// that answer nobody (outcomes, episode ends) are retried by CheckTimeouts (once a second at
// most) and at Shutdown; unstored_writes() says what is still owed. One refused write in a
// decision round fails the round's other writes at once, so a locked database holds the hub's
// thread for one busy timeout per round, not one per robot.
//
// Limits from outside (HubConfig): per-robot bytes of queued observations (QUEUE_FULL, the
// robot is dropped), Hello.fleet_size <= max_robots, the first round's wait for the fleet,
// map_hint resolution, a beam count that fits an Observation in the frame limit, and a
// back-off for peers whose authentication failed.
//
// Operators (protocol version 2, server/operator_commands.cc): a session that says
// OperatorHello instead of Hello is an operator: admitted with HubConfig::operator_token (or,
// without one, from loopback only), never a robot, never dropped for silence. It may pause,
// resume and stop the open episode, send its robots home, take a robot out of service and back
// and set the target coverage (OperatorCommand, answered CommandAck or Error BAD_COMMAND), ask
// for a FleetStatus, and watch the FleetEvent stream. While paused, stopped, returning home or
// out of service, a robot's GoalRequest is answered at once by a Goal without target (PAUSED,
// STOPPED, RETURNED_HOME, OUT_OF_SERVICE; step 0, not stored: nothing was decided) or by its
// start pose (a stored decision); such a robot never holds a sync round up. Nothing an
// operator does changes a decision of an episode it does not touch.
//
// Threading: one thread (see server/fleet_hub.h). Time: wall-clock, from "clock".

#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/grid_geometry.h"
#include "proto/convert.h"
#include "server/coordinator.h"
#include "server/fleet_hub.h"
#include "storage/observation_recorder.h"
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
  // The operators' secret (vorexd --operator-token, key operator_token). Empty: only loopback
  // operators are admitted (with any token).
  std::string operator_token;
  int max_robots = 64;  // per episode
  // The merged map of an episode whose first robot proposes none, and the most cells a
  // proposed map may have.
  GridGeometry default_map = GridGeometry(0.05, {-25.0, -25.0}, {1000, 1000});
  int64_t max_map_cells = 16'000'000;
  uint32_t max_frame_bytes = 64 * 1024;  // [bytes], stated in Welcome (the transport enforces it)
  double silence_timeout_s = 30.0;       // [s] a robot silent this long is dropped
  double hello_timeout_s = 10.0;         // [s] a session that has not said Hello by then is closed
  // [s] with the sync schedule, how long the first round of an episode waits for the first
  // robot's Hello.fleet_size robots; then it starts with the robots present.
  double first_round_timeout_s = 30.0;
  // [bytes] of observations one robot may have queued for the next sync round (its scans'
  // ranges plus a fixed per-observation overhead); one more is answered QUEUE_FULL and the
  // robot is dropped.
  size_t max_queued_bytes_per_robot = 8 * 1024 * 1024;
  // [m/cell] the range a Hello.map_hint resolution must lie in (BAD_VALUE otherwise).
  double min_map_resolution = 0.001;
  double max_map_resolution = 10.0;
  // Authentication back-off, per peer address: after this many failed Hellos in a row
  // (BAD_TOKEN) the peer's Hellos are refused unchecked for "auth_backoff_s", doubling with
  // every further failure up to "auth_backoff_max_s"; a successful Hello forgets the peer.
  int auth_failures_before_backoff = 3;
  double auth_backoff_s = 1.0;       // [s]
  double auth_backoff_max_s = 60.0;  // [s]
  // Goal requests per robot and second (a token bucket holding "goal_request_burst").
  double max_goal_requests_per_s = 100.0;
  double goal_request_burst = 20.0;
  // Store a merged-map snapshot every this many rounds (and at the episode's end); 0: only at
  // the end.
  int snapshot_every_steps = 0;
  // What is stored of the robots' observations besides the map: the pose stream (one pose per
  // robot and pose_interval_s) and, with "scans", their scans (storage.pose_interval_s,
  // storage.record_scans). Written with each decision round and at the episode's end; not
  // owed (a refused write loses those poses, never a decision).
  RecordingOptions recording;
  // Each decision round's time budget for the strategy (CoordinatorConfig::decision_budget;
  // vorexd --decision-budget-ms, key decision_budget_ms); zero: none, decisions never depend on
  // time. Robots a round leaves undecided get a Goal without target, reason out_of_time.
  std::chrono::nanoseconds decision_budget{0};
  // Every episode's target coverage as a known share of the merged map (vorexd
  // --target-coverage, key target_coverage; CoordinatorConfig::done_known_share): once reached,
  // every robot is answered done. Unset: none (the fleet ends its episodes). An operator's
  // SET_TARGET_COVERAGE changes the open episode's.
  std::optional<double> target_coverage;
  // AlignmentParams::confirmations of every episode's coordinator (--alignment-confirmations,
  // key alignment_confirmations): registrations after the first an odom robot's match needs.
  int alignment_confirmations = 1;
  // AlignmentParams::witness_scans (--alignment-witnesses, key alignment_witnesses): scans of
  // other robots that saw through where an odom robot would stand that refuse its match or
  // undo its estimate; 0: no witness check (robots invisible to each other's LiDAR).
  int alignment_witnesses = 2;
  // vorexd --return-home (key return_home): when a sync round answers every robot no target
  // (done, or no reachable frontier for any of them), the robots are sent home instead, as by
  // an operator's RETURN_HOME: each robot's next goal is its start pose, then returned_home.
  // The episode is stored with the reason exploration ended (success, no_frontier).
  bool return_home = false;
  // Checkpoints (storage/SCHEMA.md, episode_checkpoints): the open episode's state (robots,
  // goals, rounds, the coordinator's bookkeeping, the strategy's memory) is stored in the same
  // transaction as every decision round's decisions, and whenever a robot joins, leaves or
  // comes back or an operator command changes the episode; the merged map with the first
  // round and every "checkpoint_map_every_rounds" rounds (storage.checkpoint_map_every_rounds).
  // A daemon restarted on the database resumes the episode from it (Resume). Off: none.
  bool checkpoint = true;
  int checkpoint_map_every_rounds = 1;
};

// An observer of the hub's episodes for live viewers (server/foxglove_ws.h). The hub calls it
// on its thread, after acting on what it reports; it must not throw nor call the hub back, and
// nothing it does changes a decision. Stamps are the robots' [s].
class LiveView {
 public:
  virtual ~LiveView() = default;
  // The merged map, made only when the view asks for it (valid during the call).
  using MapSource = std::function<const OccupancyGrid&()>;
  // A robot admitted to the open episode, and its leaving (Bye, lost, closed, episode end).
  virtual void OnRobotJoined(RobotId robot, const std::string& name) = 0;
  virtual void OnRobotLeft(RobotId robot) = 0;
  // An observation, checked, as it arrives (before a sync round applies it).
  virtual void OnPose(RobotId robot, double stamp_s, const Pose2& pose, const LaserScan& scan) = 0;
  // A decision as sent: the target (none: the robot got no target) and the cell its strategy
  // used, a geodesic one's runs in "cell_geometry" (the decision's merged map).
  virtual void OnDecision(RobotId robot, double stamp_s, const std::optional<Pose2>& target,
                          const DecisionCell& cell, const GridGeometry& cell_geometry) = 0;
  // After every decision round: "step" as Coordinator::step.
  virtual void OnRound(double stamp_s, int step, const MapSource& map) = 0;
  // The episode ended: every robot still in it leaves with it; "overlap" as the fleet reported
  // it, if it did.
  virtual void OnEpisodeEnded(double stamp_s, int step, const MapSource& map,
                              std::optional<double> overlap) = 0;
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
  void RefuseAuthentication(SessionId session, const std::string& message, bool answer) override;
  bool InAuthBackoff(const std::string& peer_address) const override;
  void Closed(SessionId session) override;
  void SetMapListener(MapListener listener) override;
  // "view" (not owned; null: none) is told of every episode from now on (see LiveView).
  void SetLiveView(LiveView* view) { live_view_ = view; }

  // Closes the sessions that have been silent too long (Error.TIMEOUT). Call every second or so.
  void CheckTimeouts();
  // Tells every session the server is stopping (Bye) and closes it; the open episode, if any,
  // is stored as interrupted. Later Opens are refused.
  void Shutdown(const std::string& reason);

  // Makes "resumable" (RunStore::FindResumableEpisode; an episode of this hub's run, left open
  // by a daemon that died) the open episode again, as its checkpoint has it (the merged map
  // as of the checkpoint's map round). Its robots are disconnected, each keeping its place for
  // "grace_s" [s]: a Hello with its name takes it back (Reconnect), and the next round waits
  // for all of them until then. A robot whose last Goal may not have reached it (it asks
  // again with the stamp that Goal answered) is sent that Goal again, not a new decision.
  // Robots not back within "grace_s" are dropped; when none comes back, the episode is stored
  // as interrupted. The run's later episodes follow its index. Throws std::invalid_argument
  // when the checkpoint cannot be read or is of another strategy or policy than this hub's,
  // leaving no episode open.
  void Resume(const ResumableEpisode& resumable, double grace_s);

  int session_count() const { return static_cast<int>(sessions_.size()); }
  int episode_count() const { return episodes_started_; }
  // Robots in the open episode (0 when none is open).
  int robot_count() const;
  // [bytes] of observations queued for the next sync round, over all robots.
  size_t queued_bytes() const;
  // What the hub could not store and still owes the database (outcomes, episode ends), one
  // description each; empty when everything is stored. Retried by CheckTimeouts and Shutdown.
  std::vector<std::string> unstored_writes() const;
  // Writes the database refused since the start (each retry that fails counts).
  int64_t storage_failures() const { return storage_failures_; }
  // Decision rounds whose strategy ran out of HubConfig::decision_budget, since the start (each
  // is logged as it happens).
  int64_t out_of_time_decisions() const { return out_of_time_decisions_; }

 private:
  struct Session {
    std::shared_ptr<SessionSink> sink;
    std::chrono::steady_clock::time_point opened, last_heard;
    std::optional<RobotId> robot;
    double request_tokens = 0.0;
    std::chrono::steady_clock::time_point tokens_at;
    bool closing = false;
    bool is_operator = false;  // said OperatorHello (version 2)
    bool watching = false;     // an operator that asked for the FleetEvent stream
  };
  struct PendingEvent {
    double stamp_s = 0.0;
    int kind = 0;  // 0 observation, 1 outcome: the in-process runner's order within a tick
    RobotId robot;
    uint64_t seq = 0;
    wire::ObservationInfo observation;          // kind 0
    GoalStatus outcome = GoalStatus::kReached;  // kind 1
  };
  struct EpisodeRobot {
    SessionId session = 0;
    std::string name;
    int beams = 0;
    RobotSpec spec;  // as its Hello declared it (stored with the robot)
    bool active = true;
    std::optional<double> pending_request;  // the stamp of its unanswered goal request
    // The latest stamp of its observations, outcomes and goal requests so far (sync schedule).
    double last_event_stamp_s = -INFINITY;
    std::optional<DecisionId> open_decision;
    bool last_goal_empty = false;
    bool stored = false;      // its robots row is in the database (AddRobot succeeded)
    int goals_answered = 0;   // Goals decided for it, with or without a target: the next step
    size_t queued_bytes = 0;  // of its observations in Episode::pending
    // A decision made for it whose storing failed: sent once stored (its next GoalRequest).
    struct Unsent {
      NewDecision decision;
      wire::GoalInfo goal;
    };
    std::optional<Unsent> unsent;
    // Its last Goal from a decision round, with the stamp of the request it answered (kept in
    // the checkpoint). After a Resume, "resend" holds it until the robot shows it got it (an
    // outcome, or a request with another stamp); a request with that stamp gets it again.
    struct SentGoal {
      wire::GoalInfo goal;
      double request_stamp_s = 0.0;
    };
    std::optional<SentGoal> last_goal, resend;
    // A resumed robot not back by then is dropped (else the silence timeout counts).
    std::optional<std::chrono::steady_clock::time_point> drop_at;
    // Operator state (server/operator_commands.cc).
    Pose2 start_pose;   // its Hello.start_pose: "home" (an odom robot's: Coordinator::odom_poses)
    bool odom = false;  // an odom robot: its Hello had no start pose (version 2)
    int alignment_revision = 0;  // of the last MapAlignment sent to it
    bool in_service = true;      // false: retired by an operator
    enum class Home { kNotAsked, kDriving, kHome } home = Home::kNotAsked;
    int home_attempts = 0;              // home goals given since the return home began
    std::optional<Pose2> current_goal;  // its last Goal's target, until its outcome
    NoTargetReason last_no_target = NoTargetReason::kNone;
    std::chrono::steady_clock::time_point last_heard;  // for FleetStatus
    // Its session closed without a Bye (killed, a network cut): its place (id, episode) is
    // kept for the silence timeout, out of every decision meanwhile; a Hello with its name
    // takes it back (Reconnect), else it is dropped (CheckTimeouts).
    bool connected = true;
    std::chrono::steady_clock::time_point disconnected_at;
  };
  struct Episode {
    std::unique_ptr<Coordinator> coordinator;
    std::optional<EpisodeId> stored;
    uint64_t seed = 0;  // the strategy's (CoordinatorConfig::seed)
    uint32_t fleet_size = 0;
    std::map<RobotId, EpisodeRobot> robots;
    std::vector<PendingEvent> pending;  // a heap in EventAfter's order (Queue)
    uint64_t next_seq = 0;
    int rounds = 0;
    int64_t out_of_time_rounds = 0;  // the coordinator's count, as last logged
    size_t alignments_stored = 0;    // entries of the coordinator's alignment_log() stored
    double last_stamp_s = 0.0;
    std::optional<wire::EpisodeReport> report;
    std::chrono::steady_clock::time_point started_at;
    int index = 0;                     // 0, 1, 2... within the run
    ObservationRecorder observations;  // poses and scans not yet stored (HubConfig::recording)
    // Operator state (server/operator_commands.cc).
    bool paused = false;
    bool stopped = false;  // its end is stored (as "stopped") already
    bool homing = false;   // a return home is under way
    // What began the return home: unset, an operator's "home" (stored returned_home); else
    // the end of exploration --return-home followed (success, no_frontier).
    std::optional<EpisodeStatus> home_cause;
    // Resumed (DecisionHub::Resume): until then a round waits for every robot to come back.
    std::optional<std::chrono::steady_clock::time_point> resume_until;
  };
  struct OwedWrite {
    std::string what;
    std::function<void()> write;
  };
  struct AuthFailures {
    int count = 0;
    double next_backoff_s = 0.0;
    std::chrono::steady_clock::time_point last_failure, refused_until;
  };

  void OnHello(SessionId id, Session& session, const wire::Hello& hello);
  void OnObservation(SessionId id, Session& session, const wire::Observation& observation);
  void OnGoalRequest(Session& session, const wire::GoalRequest& request);
  void OnOutcome(Session& session, const wire::GoalOutcome& outcome);
  void OnReport(Session& session, const wire::EpisodeReport& report);
  // Operators (server/operator_commands.cc).
  void OnOperatorHello(Session& session, const wire::OperatorHello& hello);
  void OnCommand(Session& session, const wire::OperatorCommand& command);
  void OnStatusRequest(Session& session, const wire::StatusRequest& request);
  // Carries out "command" on the open episode; the CommandAck's text. Throws HubError
  // (BAD_COMMAND) naming the bad input.
  std::string Execute(const wire::OperatorCommand& command);
  // Begins the open episode's return home ("cause": unset, an operator's; else the end of
  // exploration --return-home follows) and answers the robots waiting for a goal.
  void BeginReturnHome(std::optional<EpisodeStatus> cause);
  // The answer an operator's state gives "robot"'s goal request instead of the strategy's
  // (sent, true), or false when the strategy is to decide.
  bool AnswerForOperator(RobotId id, EpisodeRobot& robot, double stamp_s);
  // Answers "robot"'s unanswered request, if any, with a Goal without target for "reason".
  void AnswerPendingWith(RobotId id, EpisodeRobot& robot, NoTargetReason reason);
  // Answers "robot"'s request of "stamp_s" [s] with a Goal without target for "reason" (step
  // 0: no round decided it). A change of the robot's reason is stored as a decision row (step
  // 0, no target, the reason) and told as GOAL_GIVEN; a repeated poll is neither.
  void SendNoTarget(RobotId id, EpisodeRobot& robot, NoTargetReason reason, double stamp_s);
  // Stores "robot"'s answer without target for "reason" (step 0) when the episode and the
  // robot are stored; a refused write is logged, not owed.
  void StoreNoTarget(RobotId id, const EpisodeRobot& robot, NoTargetReason reason, double stamp_s);
  // Sends "event" to every watching operator (stamped, with the episode's id).
  void Emit(wire::FleetEvent event);
  bool HasWatchers() const;
  wire::FleetStatus Status() const;
  // Stores the end of the open episode as "status" now (StoreOrOwe), with its current totals.
  void StoreEnd(EpisodeStatus status);
  // Fails "session" with "code": Error sent, and closed unless the code keeps it open.
  void Fail(SessionId id, wire::Error::Code code, const std::string& message);
  // The robot of "session" (which must be registered), checking the id the peer quoted.
  EpisodeRobot* RobotOf(Session& session, uint32_t quoted_id, const char* field);
  void StartEpisode(const wire::HelloInfo& hello);
  // The coordinator of an episode on "map" with strategy seed "seed".
  CoordinatorConfig CoordinatorConfigFor(const GridGeometry& map, uint64_t seed) const;
  // Checkpoints (server/episode_checkpoint.cc). WriteCheckpoint stores the open episode's
  // state (and, "with_map", its merged map) now, throwing StorageError when the database
  // refuses it (inside a caller's Transaction: with the caller's writes); CheckpointSafely
  // does it unless checkpoints are off or the episode is not stored, logging a refusal.
  void WriteCheckpoint(bool with_map);
  void CheckpointSafely(const char* why);
  std::vector<uint8_t> EncodeEpisodeState(const Episode& episode) const;
  // "dropped": the server dropped it (silence, queue full), as the operators' events say.
  void RobotLeaves(RobotId robot, const char* why, bool dropped = false);
  // The robot's session closed without a Bye: it keeps its place for the silence timeout, out
  // of service in the coordinator (its cell goes to the others, no round waits for it).
  void RobotDisconnected(RobotId robot);
  // A Hello with the name of a disconnected robot of the open episode: the session takes its
  // place back (same id, same episode, its goals and decisions) and is welcomed.
  void Reconnect(SessionId id, Session& session, RobotId robot, const wire::HelloInfo& hello);
  // Makes "robot" the robot of "session" and sends it its Welcome to "episode" in
  // "protocol_version".
  void SendWelcome(Session& session, const Episode& episode, RobotId robot,
                   uint32_t protocol_version);
  void EndEpisode(bool interrupted);
  // The totals the episode would be stored with if it ended now (its fleet's report, if any).
  EpisodeTotals TotalsOf(const Episode& episode) const;
  // Sync schedule: observations and outcomes wait in Episode::pending (a heap, the first event
  // of the round's order on top) and are applied in that order: those no robot can precede any
  // more as they arrive (ApplyReady), the rest at the round (ApplyPending).
  // The round's order: stamp, observations before outcomes, robot id, arrival (seq).
  static bool EventBefore(const PendingEvent& a, const PendingEvent& b);
  static bool EventAfter(const PendingEvent& a, const PendingEvent& b);  // the heap's order
  void Queue(PendingEvent event);
  void ApplyFirstPending();
  void ApplyReady();
  void ApplyPending();
  void TryRound();
  void Decide(const std::vector<RobotId>& robots, double stamp_s);
  // Sends each odom robot of the open episode whose alignment changed its MapAlignment.
  void SendAlignments();
  // Stores the episode's buffered poses and scans (StoreSafely: refused, they are dropped).
  void FlushObservations(Episode& episode);
  // Stores the robots' decisions (and robots rows still missing) together with the episode's
  // checkpoint, in one transaction, then sends the Goals; when storage fails, nothing of it is
  // stored, and each robot keeps its goal as "unsent" and is answered STORAGE_UNAVAILABLE.
  // "request_stamps" [s]: the request each goal answers.
  void Deliver(std::vector<std::pair<RobotId, EpisodeRobot::Unsent>> goals,
               const std::vector<double>& request_stamps);
  // Runs "write"; false (logged, counted) when the database refused it.
  bool StoreSafely(const std::string& what, const std::function<void()>& write);
  // Runs "write": done, refused for a reason that may pass (locked, full, read-only, I/O), or
  // refused for good (a constraint, a bug), which no retry mends.
  enum class WriteResult { kOk, kTransient, kPermanent };
  WriteResult Write(const std::string& what, const std::function<void()>& write);
  // Runs "write", or keeps it to retry later when the database refuses it for a reason that
  // may pass (behind the writes already owed, in order).
  void StoreOrOwe(const std::string& what, std::function<void()> write);
  void RetryOwedWrites();
  // While one lives, the first refused write fails the later ones at once (see StoreSafely).
  class WriteBatch {
   public:
    explicit WriteBatch(DecisionHub& hub);
    ~WriteBatch();
    WriteBatch(const WriteBatch&) = delete;
    WriteBatch& operator=(const WriteBatch&) = delete;

   private:
    DecisionHub& hub_;
  };
  // The episode as the log and Welcome name it: its stored id (Welcome.episode_id).
  std::string EpisodeLabel(const Episode& episode) const;
  // True when "session"'s peer is in its authentication back-off: then BAD_TOKEN was sent and
  // the session closed.
  bool RefusedByAuthBackoff(Session& session);
  void NoteAuthFailure(const Session& session);

  HubConfig config_;
  RunStore* store_;
  std::optional<RunId> run_;
  Clock clock_;
  MapListener map_listener_;
  LiveView* live_view_ = nullptr;
  std::map<SessionId, Session> sessions_;
  SessionId next_session_ = 1;
  std::optional<Episode> episode_;
  int episodes_started_ = 0;
  bool shut_down_ = false;
  std::vector<OwedWrite> owed_;
  int64_t storage_failures_ = 0;
  int64_t out_of_time_decisions_ = 0;
  bool storage_failing_ = false;     // the last write failed (recovery is logged once)
  bool in_round_ = false;            // Decide is storing a round's writes
  bool round_write_failed_ = false;  // ... and one of them failed: the rest fail at once
  std::chrono::steady_clock::time_point last_owed_retry_{};
  std::map<std::string, AuthFailures> auth_failures_;  // by SessionSink::PeerAddress
};

// Compares two secrets in time independent of where they differ (length still shows).
bool ConstantTimeEquals(std::string_view a, std::string_view b);

}  // namespace vorex
