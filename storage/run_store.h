#pragma once
// The typed API over the vorex database: runs, their episodes, the robots of each episode,
// every decision (goal) with its outcome, per-step metrics, merged-map snapshots and policy
// checkpoints. The tables are documented in storage/SCHEMA.md.
//
// Durability: every call that writes commits before it returns (in WAL mode with
// synchronous=NORMAL, see storage/sqlite.h), so a decision recorded before a robot is answered
// survives a kill -9 of the process right after. A caller that holds a Transaction on
// database() makes the calls inside it one atomic unit instead (each call is then a savepoint).
//
// Failures (SQLite errors, constraint violations such as an unknown episode, malformed stored
// values) throw StorageError. Not thread-safe: use one RunStore from one thread (or strand) at a
// time.
//
// One writing process per file: a RunStore opened for writing holds the database's owner lock
// (storage/owner_lock.h) for its lifetime, so a second process (a second vorexd, a `vorex sim
// --db` on the daemon's file) is refused at open, naming the owner's PID, before it reads or
// writes a row. Several RunStores of one process share the lock. Read-only RunStores take no
// lock and work while another process owns the file (busy_timeout covers its write locks).

#include <chrono>
#include <compare>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/decision_record.h"
#include "core/goal_status.h"
#include "core/laser_scan.h"
#include "core/occupancy_grid.h"
#include "core/odom_alignment.h"
#include "core/pose.h"
#include "core/robot_spec.h"
#include "storage/owner_lock.h"
#include "storage/sqlite.h"

namespace vorex {

// A row id of one table; distinct types so a run id is never passed as an episode id.
template <typename Tag>
struct StoredId {
  int64_t value = 0;
  friend auto operator<=>(const StoredId&, const StoredId&) = default;
};
using RunId = StoredId<struct RunIdTag>;
using EpisodeId = StoredId<struct EpisodeIdTag>;
using StoredRobotId = StoredId<struct StoredRobotIdTag>;
using DecisionId = StoredId<struct DecisionIdTag>;
using CheckpointId = StoredId<struct CheckpointIdTag>;

enum class RunStatus { kRunning, kFinished, kInterrupted };
enum class EpisodeStatus {
  kRunning,
  kSuccess,       // the target coverage was reached
  kStepCap,       // the step cap was reached first
  kTimeCap,       // the time cap was reached first
  kNoFrontier,    // nothing left to explore before the target coverage
  kInterrupted,   // the process ended (or was killed) while the episode ran
  kStalled,       // the fleet made no progress for too long (a fleet's EpisodeReport STALLED)
  kStopped,       // an operator stopped it (vorexd's operator API; schema version 5)
  kReturnedHome,  // an operator's return home ended it: every robot is home (schema 6)
};
// The names stored in the database: "running", "finished", "step_cap", "stalled", ...
std::string_view ToString(RunStatus status);
std::string_view ToString(EpisodeStatus status);
std::optional<RunStatus> ParseRunStatus(std::string_view name);
std::optional<EpisodeStatus> ParseEpisodeStatus(std::string_view name);
// The inverse of ToString(GoalStatus).
std::optional<GoalStatus> ParseGoalStatus(std::string_view name);

struct NewRun {
  std::string strategy{};          // e.g. "cost", "vrmatd3"
  std::string world{};             // world name or map source ("office", "maps/x.yaml", "live")
  std::string config_json = "{}";  // the effective configuration; must be valid JSON
  std::string host{};              // empty: this machine's host name
};

struct StoredRun {
  RunId id{};
  std::string started_at{};               // ISO 8601 UTC, "2025-01-31T12:00:00.123Z"
  std::optional<std::string> ended_at{};  // ISO 8601 UTC; none while running
  std::string strategy{};
  std::string world{};
  std::string config_json{};
  std::string host{};
  RunStatus status = RunStatus::kRunning;
  int episode_count = 0;
};

// How an episode ended, as EndEpisode records it.
struct EpisodeTotals {
  EpisodeStatus status = EpisodeStatus::kSuccess;  // not kRunning
  int steps = 0;                                   // decision rounds (the paper's T)
  double time_s = 0.0;                             // [s] exploration time (the paper's tau)
  double coverage = 0.0;                           // [0, 1] as the server sees it
  double overlap = 0.0;                            // [0, 1]
  double path_m = 0.0;                             // [m] summed over robots
  std::optional<double> true_coverage{};           // [0, 1], where a simulator reports it
};

struct StoredEpisode {
  EpisodeId id{};
  RunId run{};
  int index = 0;  // 0, 1, 2 ... within the run
  uint64_t seed = 0;
  std::string started_at{};
  std::optional<std::string> ended_at{};
  EpisodeStatus status = EpisodeStatus::kRunning;
  // The totals: none while running. For an interrupted episode, steps, coverage and
  // true_coverage are the last recorded step metrics (when there are any) and the rest none.
  std::optional<int> steps{};
  std::optional<double> time_s{};
  std::optional<double> coverage{};
  std::optional<double> overlap{};
  std::optional<double> path_m{};
  std::optional<double> true_coverage{};
  // What the episode ran: its own strategy and world where BeginEpisode was given them (a run
  // of `vorex eval --db` mixes several), else the run's.
  std::string strategy{};
  std::string world{};
};

struct RunDetails {
  StoredRun run{};
  std::vector<StoredEpisode> episodes{};  // by index
};

struct StoredRobot {
  StoredRobotId id{};
  EpisodeId episode{};
  int index = 0;  // the decision service's RobotId within the episode
  std::string name{};
  RobotSpec spec{};
  // kOdom: an odom robot (no start pose, issue 14): its poses and scans are in its own
  // "<robot>/odom" frame; where that lies in map is in ListAlignments. Rows before schema 9: map.
  GoalFrame frame = GoalFrame::kMap;
};

// One estimate of map -> <robot>/odom of an odom robot (core/odom_alignment.h), as the server
// made it: "alignment.aligned" false for a merge undone (its transform then identity).
struct StoredAlignment {
  int robot_index = 0;
  OdomAlignment alignment{};  // its stamp_s: the robot's stamp the estimate is from
};

// One answered goal request.
struct NewDecision {
  EpisodeId episode{};
  int robot_index = 0;             // as given to AddRobot
  int step = 0;                    // the decision round
  double stamp_s = 0.0;            // [s], the request's time stamp
  Pose2 pose{};                    // the robot's pose when decided, map frame; finite
  std::optional<Point2> target{};  // [m], map frame; none when there was nothing left to explore
  // The record's cell (core/decision_record.h): "cell" the polygon [m] of a kEuclidean cell
  // (empty otherwise), "cell_runs" the map cells of a kGeodesic one, in "cell_geometry" (the
  // decision's merged map; its resolution, origin and size are stored with the runs).
  std::vector<Point2> cell{};
  CellKind cell_kind = CellKind::kNone;  // schema 4
  std::vector<CellRun> cell_runs{};
  GridGeometry cell_geometry{};
  // Schema 4: why there is no target (kNone when there is one), and whether the decision ran
  // out of its time budget. RecordDecision reads a schema-3 writer's record as it was meant:
  // no target with kNone as kNoFrontier, a polygon with kind kNone as kEuclidean; it refuses a
  // target with a reason and a cell that contradicts its kind (StorageError).
  NoTargetReason no_target = NoTargetReason::kNone;
  bool out_of_time = false;
  // Schema 8: the frame of "pose", "target" and "cell": "map", or an unaligned odom robot's own
  // "<robot>/odom" (core/odom_alignment.h). Rows of earlier schemas read as map.
  GoalFrame frame = GoalFrame::kMap;
};

// The stored form of "record" (core/decision_record.h), decided in round "step" at "stamp_s"
// [s] on a merged map of "geometry": what vorexd and `vorex sim --db` both store.
NewDecision ToNewDecision(EpisodeId episode, int step, double stamp_s, const DecisionRecord& record,
                          const GridGeometry& geometry);

struct StoredDecision {
  DecisionId id{};
  EpisodeId episode{};
  int robot_index = 0;
  std::string robot_name{};
  int step = 0;
  double stamp_s = 0.0;
  Pose2 pose{};
  std::optional<Point2> target{};
  std::vector<Point2> cell{};  // as NewDecision
  CellKind cell_kind = CellKind::kNone;
  std::vector<CellRun> cell_runs{};
  GridGeometry cell_geometry{};
  NoTargetReason no_target = NoTargetReason::kNone;
  bool out_of_time = false;
  GoalFrame frame = GoalFrame::kMap;        // as NewDecision
  std::optional<GoalStatus> outcome{};      // none until SetDecisionOutcome
  std::optional<double> outcome_stamp_s{};  // [s]
  std::string decided_at{};                 // ISO 8601 UTC, wall clock
};

// One sample of a robot's pose stream (schema 3), as RecordPoses takes it.
struct NewPose {
  int robot_index = 0;   // as given to AddRobot
  double stamp_s = 0.0;  // [s], the observation's time stamp
  Pose2 pose{};          // map frame; finite
};

struct StoredPose {
  StoredRobotId robot;  // robots row (ListRobots maps it to the index and name)
  double stamp_s;       // [s]
  Pose2 pose;           // map frame
};

// One LiDAR scan with the pose it was taken from (schema 3), as RecordScan takes it.
struct NewScan {
  int robot_index = 0;   // as given to AddRobot
  double stamp_s = 0.0;  // [s]
  Pose2 pose{};          // the LiDAR's pose, map frame; finite
  LaserScan scan{};      // angle and range limits finite
};

// A stored scan. Ranges are stored as whole millimetres (see storage/SCHEMA.md, `scans`): a
// finite range in [0, 65.533] m reads back within 0.5 mm, a larger or infinite one as +inf, a
// NaN or negative one as NaN.
struct StoredScan {
  StoredRobotId robot;
  double stamp_s = 0.0;  // [s]
  Pose2 pose{};
  LaserScan scan{};
};

struct StepMetrics {
  int step = 0;
  double stamp_s = 0.0;                   // [s]
  double coverage = 0.0;                  // [0, 1] of the merged map, as the server sees it
  double explored_m2 = 0.0;               // [m^2] known free area of the merged map
  std::optional<double> true_coverage{};  // [0, 1], where a simulator reports it
};

struct MapSnapshot {
  int step = 0;  // the step it was stored at
  OccupancyGrid grid{};
};

// Which runs RunStore::Prune deletes. A run still running is never deleted, nor counted among
// the kept ones. Every limit that is set keeps runs; a run is deleted when no limit keeps it.
// With no limit set nothing is deleted (retention off).
struct RetentionPolicy {
  // Keep the newest "keep_runs" ended runs (by id); none: no count limit.
  std::optional<int> keep_runs{};
  // Keep the runs that ended less than "max_age_days" days ago [days] (by ended_at, the store's
  // clock); none: no age limit.
  std::optional<double> max_age_days{};
  // Count what would be deleted, delete nothing.
  bool dry_run = false;
  // After deleting, VACUUM the file to give the freed pages back to the file system (it rewrites
  // the whole file: needs up to its size in free disk and blocks readers meanwhile). Without it,
  // freed pages are reused by later writes and the file does not shrink.
  bool vacuum = false;
};

// What RunStore::Prune deleted (or, for a dry run, would delete).
struct PruneResult {
  std::vector<RunId> runs{};  // by id
  int64_t episodes = 0;
  int64_t decisions = 0;
  int64_t map_snapshots = 0;
  int64_t file_bytes_before = 0;  // [bytes] page_count * page_size
  int64_t file_bytes_after = 0;   // [bytes]; smaller only after a vacuum
};

struct NewCheckpoint {
  std::string name{};              // e.g. "vrmatd3-office"; several may share a name
  std::string algo{};              // e.g. "matd3", "vrmatd3"
  int64_t episode = 0;             // the training episode the weights are from
  std::string config_json = "{}";  // hyper-parameters etc.; must be valid JSON
  std::optional<RunId> run{};      // the run that produced it, if any
};

struct CheckpointInfo {
  CheckpointId id{};
  std::string name{};
  std::string algo{};
  int64_t episode = 0;
  std::optional<RunId> run{};
  std::string created_at{};
  std::string config_json{};
  int64_t size = 0;      // [bytes]
  std::string sha256{};  // of the bytes, 64 lower-case hex digits
};

struct Checkpoint {
  CheckpointInfo info{};
  std::vector<uint8_t> bytes{};
};

// vorexd's checkpoint of an open episode (schema 7, table episode_checkpoints): what a
// restarted daemon resumes it from. The bytes are the daemon's (server/episode_checkpoint.h);
// the store keeps them zlib-compressed and hands them back exactly.
struct EpisodeCheckpoint {
  EpisodeId episode{};
  int round = 0;                   // the decision rounds the state includes
  std::string saved_at{};          // ISO 8601 UTC
  std::vector<uint8_t> state{};    // the daemon's episode state, as saved
  std::optional<int> map_round{};  // the round the map is from; none: no map saved yet
  std::vector<uint8_t> map{};      // the merged map, as saved (empty without map_round)
};
// A running episode of a running run that has a checkpoint: what a restarted vorexd may resume.
struct ResumableEpisode {
  RunId run{};
  StoredEpisode episode{};
  EpisodeCheckpoint checkpoint{};
};

struct InterruptedCounts {
  int runs = 0;
  int episodes = 0;
};

struct RunStoreOptions {
  // Query only: no schema change, no writes, no owner lock; the file must exist at the latest
  // version.
  bool read_only = false;
  // Writable opens first run `PRAGMA quick_check` (a scan of the whole file, about a second per
  // few hundred MB) and refuse a corrupt file before anything is written to it.
  bool quick_check = true;
  int busy_timeout_ms = 5000;  // [ms]
  // The wall clock for the *_at columns; the system clock when empty.
  std::function<std::chrono::system_clock::time_point()> clock{};
  // Every commit fsync'ed (DatabaseOptions::synchronous_full): an answered decision survives a
  // power cut, not only a crash of the process. vorexd's default (storage.synchronous: full).
  bool synchronous_full = false;
};

class RunStore {
 public:
  // Opens "path" (creating it unless read-only). A writable open then, in this order: takes the
  // owner lock (refused, naming the owner's PID, when another process holds it), checks the
  // file with `PRAGMA quick_check` (refused when corrupt), brings the schema up to date and
  // switches it to WAL mode (see EnsureSchema for what else is refused). Every refusal is a
  // StorageError naming the file, and leaves the file as it was.
  explicit RunStore(const std::filesystem::path& path, RunStoreOptions options = {});

  // Marks every run and episode still "running" as "interrupted": what a server calls once,
  // on start, to close what a previous (killed) process left open. An interrupted episode's
  // ended_at is the time of its last stored decision or metrics (its last sign of life).
  // The owner lock guarantees that no other live process has runs open in the file.
  // "keep": an episode (and its run) to leave running, the one a daemon resumes.
  InterruptedCounts MarkInterrupted(std::optional<EpisodeId> keep = std::nullopt);

  RunId CreateRun(const NewRun& run);
  // Ends a running run with "status" (kFinished or kInterrupted); any of its episodes still
  // running become interrupted. Throws StorageError if the run is not running.
  void FinishRun(RunId run, RunStatus status = RunStatus::kFinished);
  std::vector<StoredRun> ListRuns();  // by id
  std::optional<RunDetails> GetRun(RunId run);
  // Deletes the ended runs "policy" does not keep, with everything they hold (episodes,
  // robots, decisions, metrics, map snapshots, poses, scans; their checkpoints stay, run set
  // to none), in one transaction. Throws StorageError for a negative limit, or on a read-only
  // store unless a dry run.
  PruneResult Prune(const RetentionPolicy& policy);

  // Starts episode "index" (unique within the run) of a run. "strategy" and "world": what this
  // episode runs when the run mixes several (empty: the run's).
  EpisodeId BeginEpisode(RunId run, int index, uint64_t seed, std::string_view strategy = {},
                         std::string_view world = {});
  // Ends a running episode. Throws StorageError if it is not running or "totals" says
  // kRunning.
  void EndEpisode(EpisodeId episode, const EpisodeTotals& totals);
  // A stopped episode's fleet reported its totals after the stop: its steps, time, overlap,
  // path and true coverage become "totals"' (its status, end time and coverage stay). Throws
  // StorageError if the episode is not stopped.
  void AmendStoppedEpisode(EpisodeId episode, const EpisodeTotals& totals);
  std::optional<StoredEpisode> GetEpisode(EpisodeId episode);
  // Ends a running episode as interrupted (its fleet left without finishing it), its totals
  // taken from its last step metrics as MarkInterrupted does. Throws StorageError if it is not
  // running.
  void InterruptEpisode(EpisodeId episode);

  // Registers robot "index" (unique within the episode) under "name"; "frame" kOdom for a robot
  // without start pose (StoredRobot::frame).
  StoredRobotId AddRobot(EpisodeId episode, int index, std::string_view name, const RobotSpec& spec,
                         GoalFrame frame = GoalFrame::kMap);
  std::vector<StoredRobot> ListRobots(EpisodeId episode);  // by index

  // Stores one estimate of an odom robot's frame (its revision unique per robot). Throws
  // StorageError when the robot is not registered in the episode, the episode is not running,
  // or a value is not finite.
  void RecordAlignment(EpisodeId episode, const StoredAlignment& alignment);
  std::vector<StoredAlignment> ListAlignments(EpisodeId episode);  // by stamp, then revision

  // Stores one decision; committed when this returns (unless inside a caller's Transaction).
  // Throws StorageError when the robot is not registered in the episode, the episode is not
  // running, or a pose or target value is not finite.
  DecisionId RecordDecision(const NewDecision& decision);
  // How decision "id" ended ("outcome" is not kActive), at "stamp_s" [s]. Overwrites an
  // earlier outcome. Throws StorageError for an unknown id.
  void SetDecisionOutcome(DecisionId id, GoalStatus outcome, double stamp_s);
  std::vector<StoredDecision> ListDecisions(EpisodeId episode);  // in the order recorded

  // Stores samples of the robots' pose streams, all in one transaction (one savepoint inside a
  // caller's). A second sample of a robot at the same stamp replaces the first. Throws
  // StorageError (nothing of the batch stored) when a robot is not registered in the episode
  // or a value is not finite.
  void RecordPoses(EpisodeId episode, std::span<const NewPose> poses);
  // Every stored pose of the episode, by robot index, then stamp.
  std::vector<StoredPose> ListPoses(EpisodeId episode);
  // Stores one scan (ranges encoded as StoredScan says); a second scan of a robot at the same
  // stamp replaces the first. Throws StorageError like RecordPoses, and for a scan whose angle
  // or range limits are not finite.
  void RecordScan(EpisodeId episode, const NewScan& scan);
  // RecordScan for each of "scans", in one transaction.
  void RecordScans(EpisodeId episode, std::span<const NewScan> scans);
  // Every stored scan of the episode, by robot index, then stamp.
  std::vector<StoredScan> ListScans(EpisodeId episode);

  // Stores the metrics of one step; a second call for the same step replaces the first.
  void RecordStepMetrics(EpisodeId episode, const StepMetrics& metrics);
  std::vector<StepMetrics> ListStepMetrics(EpisodeId episode);  // by step

  // Stores "grid" (cells bit for bit, zlib-compressed, with the CRC-32 of its cells) as the
  // merged map at "step", replacing an earlier snapshot of the same step; unless it equals
  // (geometry and every cell) the episode's newest snapshot at a step <= "step", in which case
  // nothing is written. True when a snapshot was written.
  bool SaveMapSnapshot(EpisodeId episode, int step, const OccupancyGrid& grid);
  // The map as it was at "step": the newest snapshot at a step <= "step" (its own step in
  // MapSnapshot::step), or the newest of all when "step" is none; none when there is no such
  // snapshot. Reads compressed and (schema 1) uncompressed snapshots alike. Throws
  // StorageError when the stored cells do not decompress to width * height cells or do not
  // match their CRC-32.
  std::optional<MapSnapshot> LoadMapSnapshot(EpisodeId episode, std::optional<int> step = {});
  // The steps the episode has snapshots at, ascending (LoadMapSnapshot of each gives it).
  std::vector<int> ListMapSnapshotSteps(EpisodeId episode);

  // Stores the state of a running episode at "round" (and, when "map" is given, its map at
  // the same round), replacing the episode's earlier state (and map); an earlier map stays
  // when none is given. Inside a caller's Transaction it commits with the round's decisions.
  // Throws StorageError when the episode is not running. Ending the episode (EndEpisode,
  // InterruptEpisode, MarkInterrupted, FinishRun) deletes its checkpoint.
  void SaveEpisodeCheckpoint(EpisodeId episode, int round, std::span<const uint8_t> state,
                             std::optional<std::span<const uint8_t>> map = std::nullopt);
  // The episode's checkpoint, none when it has none. Throws StorageError when a stored blob
  // does not decompress.
  std::optional<EpisodeCheckpoint> LoadEpisodeCheckpoint(EpisodeId episode);
  // The newest running episode of a running run with a checkpoint, none if there is none.
  std::optional<ResumableEpisode> FindResumableEpisode();

  // Stores "bytes" as a checkpoint, with their size and SHA-256.
  CheckpointId SaveCheckpoint(const NewCheckpoint& checkpoint, std::span<const uint8_t> bytes);
  // The checkpoint, bytes identical to those saved; none for an unknown id. Throws
  // StorageError when the stored bytes no longer match their size or SHA-256.
  std::optional<Checkpoint> LoadCheckpoint(CheckpointId id);
  // The newest checkpoint called "name", verified like LoadCheckpoint.
  std::optional<Checkpoint> LoadLatestCheckpoint(std::string_view name);
  std::vector<CheckpointInfo> ListCheckpoints();  // by id, without the bytes

  // Copies the WAL into the main file and truncates it (for a clean shutdown); harmless while
  // other connections read.
  void CheckpointWal();

  // The connection, for a caller's Transaction or for ad-hoc queries.
  Database& database() { return db_; }
  const std::filesystem::path& path() const { return db_.path(); }

  // ---- Fault injection for tests (issue 9; owned by server/, the hub's storage-failure
  // tests). Real SQLite mechanisms on this store's own connection, nothing simulated:
  // kDiskFull caps the file at its current size (PRAGMA max_page_count: a write that needs a
  // new page fails with SQLITE_FULL); kReadOnly refuses every write (PRAGMA query_only:
  // SQLITE_READONLY); kLocked has a second connection to the file hold the write lock (BEGIN
  // EXCLUSIVE: writes fail with SQLITE_BUSY once busy_timeout_ms has passed); kNone undoes
  // whichever is in force. Throws StorageError when the fault cannot be set up.
  enum class StorageFault { kNone, kDiskFull, kReadOnly, kLocked };
  void InjectFaultForTesting(StorageFault fault);
  std::optional<Database> fault_lock_for_testing_{};           // kLocked's second connection
  std::optional<int64_t> fault_max_page_count_for_testing_{};  // the cap before kDiskFull

  // ---- End of fault injection.

 private:
  std::string Now() const;
  // After an insert of "what" (a decision, an alignment) for robot "robot_index" of "episode"
  // that wrote no row: throws the StorageError that says why (no such episode, not running, or
  // no such robot in it).
  [[noreturn]] void ThrowNotRecorded(std::string_view what, EpisodeId episode, int robot_index);
  // Interrupts the running episodes (of "run", or all) and returns how many; "ended_at" none
  // means each episode's last sign of life.
  // "keep": an episode left running.
  int InterruptEpisodes(std::optional<RunId> run, const std::optional<std::string>& ended_at,
                        std::optional<EpisodeId> episode = std::nullopt,
                        std::optional<EpisodeId> keep = std::nullopt);
  // Deletes the checkpoints of episodes that are no longer running.
  void DeleteEndedCheckpoints();

  // Declared before db_: released after the connection is closed.
  std::unique_ptr<OwnerLock> lock_;
  Database db_;
  std::function<std::chrono::system_clock::time_point()> clock_;
};

// "time" as ISO 8601 UTC with milliseconds: "2025-01-31T12:00:00.123Z".
std::string FormatIso8601Utc(std::chrono::system_clock::time_point time);

}  // namespace vorex
