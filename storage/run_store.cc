#include "storage/run_store.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <nlohmann/json.hpp>

#include "storage/map_codec.h"
#include "storage/schema.h"
#include "storage/sha256.h"

namespace vorex {
namespace {

using nlohmann::json;

constexpr std::array<std::pair<RunStatus, std::string_view>, 3> kRunStatusNames = {{
    {RunStatus::kRunning, "running"},
    {RunStatus::kFinished, "finished"},
    {RunStatus::kInterrupted, "interrupted"},
}};

constexpr std::array<std::pair<EpisodeStatus, std::string_view>, 9> kEpisodeStatusNames = {{
    {EpisodeStatus::kRunning, "running"},
    {EpisodeStatus::kSuccess, "success"},
    {EpisodeStatus::kStepCap, "step_cap"},
    {EpisodeStatus::kTimeCap, "time_cap"},
    {EpisodeStatus::kNoFrontier, "no_frontier"},
    {EpisodeStatus::kInterrupted, "interrupted"},
    {EpisodeStatus::kStalled, "stalled"},
    {EpisodeStatus::kStopped, "stopped"},
    {EpisodeStatus::kReturnedHome, "returned_home"},
}};

template <typename Enum, size_t N>
std::optional<Enum> Lookup(const std::array<std::pair<Enum, std::string_view>, N>& names,
                           std::string_view name) {
  for (const auto& [value, text] : names) {
    if (text == name) return value;
  }
  return std::nullopt;
}

template <typename Enum, size_t N>
std::string_view NameOf(const std::array<std::pair<Enum, std::string_view>, N>& names, Enum value) {
  for (const auto& [v, text] : names) {
    if (v == value) return text;
  }
  return "unknown";
}

bool IsInMemory(const std::filesystem::path& path) { return path.empty() || path == ":memory:"; }

// Refuses a file whose b-trees are damaged before anything writes to it (writing to a corrupt
// file spreads the damage). Reads only.
void QuickCheck(Database& db) {
  const std::string refusing =
      "; refusing to open it for writing (nothing was written). Restore a backup, or salvage "
      "what is readable with `sqlite3 '" +
      db.path().string() + "' .recover`";
  std::vector<std::string> problems;
  try {
    Statement check = db.Prepare("PRAGMA quick_check(5)");
    while (check.Step()) problems.push_back(check.ColumnText(0));
  } catch (const StorageError& e) {
    throw StorageError("database '" + db.path().string() +
                           "' failed its integrity check (PRAGMA quick_check): " + e.what() +
                           refusing,
                       e.sqlite_code());
  }
  if (problems.size() == 1 && problems[0] == "ok") return;
  std::string found;
  for (const std::string& problem : problems) found += (found.empty() ? "" : "; ") + problem;
  throw StorageError("database '" + db.path().string() +
                     "' is corrupt (PRAGMA quick_check: " + found + ")" + refusing);
}

std::string HostName() {
  std::array<char, 256> name{};
  if (gethostname(name.data(), name.size() - 1) != 0) return "unknown";
  return name.data();
}

void RequireFinite(double value, std::string_view what) {
  if (!std::isfinite(value)) {
    throw StorageError("refusing to store a non-finite " + std::string(what));
  }
}

void RequireJson(std::string_view text, std::string_view what) {
  if (!json::accept(text)) {
    throw StorageError(std::string(what) + " is not valid JSON: " + std::string(text));
  }
}

// Seeds are uint64; SQLite integers are int64. The bits are stored unchanged, so a seed above
// 2^63 - 1 reads as negative in the sqlite3 shell but round-trips exactly.
int64_t SeedToSql(uint64_t seed) { return std::bit_cast<int64_t>(seed); }
uint64_t SeedFromSql(int64_t value) { return std::bit_cast<uint64_t>(value); }

std::string CellToJson(const std::vector<Point2>& cell) {
  json points = json::array();
  for (const Point2& p : cell) points.push_back({p.x, p.y});
  return points.dump();
}

std::vector<Point2> CellFromJson(const std::string& text, const std::filesystem::path& path) {
  try {
    std::vector<Point2> cell;
    for (const json& point : json::parse(text)) {
      cell.push_back({point.at(0).get<double>(), point.at(1).get<double>()});
    }
    return cell;
  } catch (const json::exception& e) {
    throw StorageError("malformed decision cell in '" + path.string() + "': " + e.what());
  }
}

// A geodesic cell: {"resolution": r, "origin": [x, y], "size": [w, h], "runs": [[y, x0, x1],
// ...]} (storage/SCHEMA.md).
std::string RunsToJson(const std::vector<CellRun>& runs, const GridGeometry& geometry) {
  json list = json::array();
  for (const CellRun& r : runs) list.push_back({r.y, r.x_begin, r.x_end});
  return json{{"resolution", geometry.resolution()},
              {"origin", {geometry.origin().x, geometry.origin().y}},
              {"size", {geometry.width(), geometry.height()}},
              {"runs", std::move(list)}}
      .dump();
}

void RunsFromJson(const std::string& text, const std::filesystem::path& path, StoredDecision& d) {
  try {
    const json j = json::parse(text);
    const json& origin = j.at("origin");
    const json& size = j.at("size");
    d.cell_geometry = GridGeometry(j.at("resolution").get<double>(),
                                   {origin.at(0).get<double>(), origin.at(1).get<double>()},
                                   {size.at(0).get<int>(), size.at(1).get<int>()});
    for (const json& r : j.at("runs")) {
      d.cell_runs.push_back({r.at(0).get<int>(), r.at(1).get<int>(), r.at(2).get<int>()});
    }
  } catch (const std::exception& e) {
    throw StorageError("malformed geodesic decision cell in '" + path.string() + "': " + e.what());
  }
}

std::string SpecToJson(const RobotSpec& spec) {
  const json j = {
      {"radius", spec.radius},
      {"max_linear_speed", spec.max_linear_speed},
      {"max_linear_accel", spec.max_linear_accel},
      {"max_angular_speed", spec.max_angular_speed},
      {"max_angular_accel", spec.max_angular_accel},
      {"lidar",
       {{"beams", spec.lidar.beams},
        {"angle_min", spec.lidar.angle_min},
        {"range_min", spec.lidar.range_min},
        {"range_max", spec.lidar.range_max},
        {"range_noise_stddev", spec.lidar.range_noise_stddev}}},
  };
  return j.dump();
}

// Missing keys keep RobotSpec's defaults.
RobotSpec SpecFromJson(const std::string& text, const std::filesystem::path& path) {
  try {
    const json j = json::parse(text);
    RobotSpec spec;
    spec.radius = j.value("radius", spec.radius);
    spec.max_linear_speed = j.value("max_linear_speed", spec.max_linear_speed);
    spec.max_linear_accel = j.value("max_linear_accel", spec.max_linear_accel);
    spec.max_angular_speed = j.value("max_angular_speed", spec.max_angular_speed);
    spec.max_angular_accel = j.value("max_angular_accel", spec.max_angular_accel);
    if (j.contains("lidar")) {
      const json& l = j.at("lidar");
      spec.lidar.beams = l.value("beams", spec.lidar.beams);
      spec.lidar.angle_min = l.value("angle_min", spec.lidar.angle_min);
      spec.lidar.range_min = l.value("range_min", spec.lidar.range_min);
      spec.lidar.range_max = l.value("range_max", spec.lidar.range_max);
      spec.lidar.range_noise_stddev = l.value("range_noise_stddev", spec.lidar.range_noise_stddev);
    }
    return spec;
  } catch (const json::exception& e) {
    throw StorageError("malformed robot spec in '" + path.string() + "': " + e.what());
  }
}

// Scan ranges as little-endian uint16 millimetres (the `u16_mm` encoding of SCHEMA.md).
constexpr uint16_t kScanRangeInfinite = 65535;  // above 65.533 m, or +inf
constexpr uint16_t kScanRangeInvalid = 65534;   // NaN or negative

std::vector<uint8_t> EncodeRanges(const std::vector<float>& ranges) {
  std::vector<uint8_t> bytes(2 * ranges.size());
  for (size_t i = 0; i < ranges.size(); ++i) {
    const float r = ranges[i];
    uint16_t v = kScanRangeInvalid;
    if (r >= 0.0f) {  // false for NaN
      const double mm = std::round(static_cast<double>(r) * 1000.0);
      v = mm < kScanRangeInvalid ? static_cast<uint16_t>(mm) : kScanRangeInfinite;
    }
    bytes[2 * i] = static_cast<uint8_t>(v & 0xff);
    bytes[2 * i + 1] = static_cast<uint8_t>(v >> 8);
  }
  return bytes;
}

std::vector<float> DecodeRanges(const std::vector<uint8_t>& bytes) {
  std::vector<float> ranges(bytes.size() / 2);
  for (size_t i = 0; i < ranges.size(); ++i) {
    const uint16_t v = static_cast<uint16_t>(bytes[2 * i] | (bytes[2 * i + 1] << 8));
    ranges[i] = v == kScanRangeInfinite  ? std::numeric_limits<float>::infinity()
                : v == kScanRangeInvalid ? std::numeric_limits<float>::quiet_NaN()
                                         : static_cast<float>(v) / 1000.0f;
  }
  return ranges;
}

void RequireFinitePose(const Pose2& pose, std::string_view what) {
  RequireFinite(pose.x, std::string(what) + " x");
  RequireFinite(pose.y, std::string(what) + " y");
  RequireFinite(pose.yaw, std::string(what) + " yaw");
}

template <typename Enum>
Enum ParseOrThrow(std::optional<Enum> value, const std::string& text, std::string_view what) {
  if (!value) throw StorageError("unknown " + std::string(what) + " '" + text + "' in database");
  return *value;
}

constexpr std::string_view kRunColumns =
    "r.id, r.started_at, r.ended_at, r.strategy, r.world, r.config, r.host, r.status, "
    "(SELECT count(*) FROM episodes e WHERE e.run_id = r.id)";

StoredRun ReadRun(const Statement& q) {
  StoredRun run;
  run.id = RunId{q.ColumnInt(0)};
  run.started_at = q.ColumnText(1);
  run.ended_at = q.ColumnOptionalText(2);
  run.strategy = q.ColumnText(3);
  run.world = q.ColumnText(4);
  run.config_json = q.ColumnText(5);
  run.host = q.ColumnText(6);
  const std::string status = q.ColumnText(7);
  run.status = ParseOrThrow(ParseRunStatus(status), status, "run status");
  run.episode_count = static_cast<int>(q.ColumnInt(8));
  return run;
}

constexpr std::string_view kEpisodeColumns =
    "id, run_id, episode_index, seed, started_at, ended_at, status, steps, time_s, coverage, "
    "overlap, path_m, true_coverage, "
    "coalesce(strategy, (SELECT r.strategy FROM runs r WHERE r.id = episodes.run_id)), "
    "coalesce(world, (SELECT r.world FROM runs r WHERE r.id = episodes.run_id))";

StoredEpisode ReadEpisode(const Statement& q) {
  StoredEpisode e;
  e.id = EpisodeId{q.ColumnInt(0)};
  e.run = RunId{q.ColumnInt(1)};
  e.index = static_cast<int>(q.ColumnInt(2));
  e.seed = SeedFromSql(q.ColumnInt(3));
  e.started_at = q.ColumnText(4);
  e.ended_at = q.ColumnOptionalText(5);
  const std::string status = q.ColumnText(6);
  e.status = ParseOrThrow(ParseEpisodeStatus(status), status, "episode status");
  if (const auto steps = q.ColumnOptionalInt(7)) e.steps = static_cast<int>(*steps);
  e.time_s = q.ColumnOptionalDouble(8);
  e.coverage = q.ColumnOptionalDouble(9);
  e.overlap = q.ColumnOptionalDouble(10);
  e.path_m = q.ColumnOptionalDouble(11);
  e.true_coverage = q.ColumnOptionalDouble(12);
  e.strategy = q.ColumnOptionalText(13).value_or("");
  e.world = q.ColumnOptionalText(14).value_or("");
  return e;
}

constexpr std::string_view kCheckpointColumns =
    "id, name, algo, episode, run_id, created_at, config, size, sha256";

CheckpointInfo ReadCheckpointInfo(const Statement& q) {
  CheckpointInfo info;
  info.id = CheckpointId{q.ColumnInt(0)};
  info.name = q.ColumnText(1);
  info.algo = q.ColumnText(2);
  info.episode = q.ColumnInt(3);
  if (const auto run = q.ColumnOptionalInt(4)) info.run = RunId{*run};
  info.created_at = q.ColumnText(5);
  info.config_json = q.ColumnText(6);
  info.size = q.ColumnInt(7);
  info.sha256 = q.ColumnText(8);
  return info;
}

// The checkpoint in the current row of "q" (kCheckpointColumns, then the blob), verified.
Checkpoint ReadCheckpoint(const Statement& q, const std::filesystem::path& path) {
  Checkpoint checkpoint{ReadCheckpointInfo(q), q.ColumnBlob(9)};
  const CheckpointInfo& info = checkpoint.info;
  if (static_cast<int64_t>(checkpoint.bytes.size()) != info.size ||
      Sha256Hex(checkpoint.bytes) != info.sha256) {
    throw StorageError("checkpoint " + std::to_string(info.id.value) + " ('" + info.name +
                       "') in '" + path.string() +
                       "' does not match its stored size and SHA-256: it is corrupt");
  }
  return checkpoint;
}

}  // namespace

std::string_view ToString(RunStatus status) { return NameOf(kRunStatusNames, status); }
std::string_view ToString(EpisodeStatus status) { return NameOf(kEpisodeStatusNames, status); }
std::optional<RunStatus> ParseRunStatus(std::string_view name) {
  return Lookup(kRunStatusNames, name);
}
std::optional<EpisodeStatus> ParseEpisodeStatus(std::string_view name) {
  return Lookup(kEpisodeStatusNames, name);
}

std::optional<GoalStatus> ParseGoalStatus(std::string_view name) {
  for (GoalStatus s : {GoalStatus::kActive, GoalStatus::kReached, GoalStatus::kUnreachable,
                       GoalStatus::kBlocked, GoalStatus::kTimedOut}) {
    if (ToString(s) == name) return s;
  }
  return std::nullopt;
}

std::string FormatIso8601Utc(std::chrono::system_clock::time_point time) {
  using std::chrono::duration_cast;
  using std::chrono::milliseconds;
  using std::chrono::seconds;
  const auto since_epoch = time.time_since_epoch();
  auto whole = duration_cast<seconds>(since_epoch);
  auto millis = duration_cast<milliseconds>(since_epoch - whole).count();
  if (millis < 0) {  // before 1970: keep the milliseconds in [0, 1000)
    whole -= seconds(1);
    millis += 1000;
  }
  const std::time_t t = static_cast<std::time_t>(whole.count());
  std::tm utc{};
  gmtime_r(&t, &utc);
  std::array<char, 64> text{};
  std::snprintf(text.data(), text.size(), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(millis));
  return text.data();
}

RunStore::RunStore(const std::filesystem::path& path, RunStoreOptions options)
    : db_(path, DatabaseOptions{.read_only = options.read_only,
                                .busy_timeout_ms = options.busy_timeout_ms,
                                .synchronous_full = options.synchronous_full}),
      clock_(options.clock ? std::move(options.clock)
                           : [] { return std::chrono::system_clock::now(); }) {
  // The connection is open but has read no row yet (a file that is a directory or not SQLite
  // was refused before any lock file is made). The lock comes before the first row is read:
  // a second process never sees, let alone changes, what the owner is writing.
  if (!options.read_only && !IsInMemory(path)) lock_ = OwnerLock::Acquire(path);
  if (!options.read_only && options.quick_check) QuickCheck(db_);
  EnsureSchema(db_);
}

std::string RunStore::Now() const { return FormatIso8601Utc(clock_()); }

int RunStore::InterruptEpisodes(std::optional<RunId> run,
                                const std::optional<std::string>& ended_at,
                                std::optional<EpisodeId> episode, std::optional<EpisodeId> keep) {
  Statement update = db_.Prepare(R"sql(
UPDATE episodes SET
  status = 'interrupted',
  ended_at = coalesce(?1, max(
      coalesce((SELECT max(decided_at) FROM decisions d WHERE d.episode_id = episodes.id),
               started_at),
      coalesce((SELECT max(recorded_at) FROM step_metrics m WHERE m.episode_id = episodes.id),
               started_at))),
  steps = coalesce(
      (SELECT max(step) FROM step_metrics m WHERE m.episode_id = episodes.id),
      (SELECT max(step) FROM decisions d WHERE d.episode_id = episodes.id)),
  coverage = (SELECT coverage FROM step_metrics m WHERE m.episode_id = episodes.id
              ORDER BY step DESC LIMIT 1),
  true_coverage = (SELECT true_coverage FROM step_metrics m WHERE m.episode_id = episodes.id
                   ORDER BY step DESC LIMIT 1)
WHERE status = 'running' AND (?2 IS NULL OR run_id = ?2) AND (?3 IS NULL OR id = ?3)
  AND (?4 IS NULL OR id != ?4)
)sql");
  update.BindOptionalText(1, ended_at);
  update.BindOptionalInt(2, run ? std::optional<int64_t>(run->value) : std::nullopt);
  update.BindOptionalInt(3, episode ? std::optional<int64_t>(episode->value) : std::nullopt);
  update.BindOptionalInt(4, keep ? std::optional<int64_t>(keep->value) : std::nullopt);
  update.Run();
  const int changed = static_cast<int>(db_.Changes());
  DeleteEndedCheckpoints();
  return changed;
}

void RunStore::DeleteEndedCheckpoints() {
  db_.Prepare(R"sql(
DELETE FROM episode_checkpoints
WHERE episode_id IN (SELECT id FROM episodes WHERE status != 'running')
)sql")
      .Run();
}

void RunStore::InterruptEpisode(EpisodeId episode) {
  Transaction transaction(db_);
  if (InterruptEpisodes(std::nullopt, Now(), episode) != 1) {
    throw StorageError("episode " + std::to_string(episode.value) + " is not running");
  }
  transaction.Commit();
}

InterruptedCounts RunStore::MarkInterrupted(std::optional<EpisodeId> keep) {
  Transaction transaction(db_);
  InterruptedCounts counts;
  std::optional<int64_t> keep_run;
  if (keep) {
    Statement q = db_.Prepare("SELECT run_id FROM episodes WHERE id = ?1 AND status = 'running'");
    q.BindInt(1, keep->value);
    if (!q.Step()) {
      throw StorageError("episode " + std::to_string(keep->value) + " is not running");
    }
    keep_run = q.ColumnInt(0);
  }
  counts.episodes = InterruptEpisodes(std::nullopt, std::nullopt, std::nullopt, keep);
  db_.Prepare(R"sql(
UPDATE runs SET
  status = 'interrupted',
  ended_at = max(started_at, coalesce(
      (SELECT max(ended_at) FROM episodes e WHERE e.run_id = runs.id), started_at))
WHERE status = 'running' AND (?1 IS NULL OR id != ?1)
)sql")
      .BindOptionalInt(1, keep_run)
      .Run();
  counts.runs = static_cast<int>(db_.Changes());
  transaction.Commit();
  return counts;
}

RunId RunStore::CreateRun(const NewRun& run) {
  RequireJson(run.config_json, "run config");
  Transaction transaction(db_);
  db_.Prepare(
         "INSERT INTO runs (started_at, strategy, world, config, host, status) "
         "VALUES (?1, ?2, ?3, ?4, ?5, 'running')")
      .BindText(1, Now())
      .BindText(2, run.strategy)
      .BindText(3, run.world)
      .BindText(4, run.config_json)
      .BindText(5, run.host.empty() ? HostName() : run.host)
      .Run();
  const RunId id{db_.LastInsertRowId()};
  transaction.Commit();
  return id;
}

void RunStore::FinishRun(RunId run, RunStatus status) {
  if (status == RunStatus::kRunning) {
    throw StorageError("FinishRun needs an end status, not 'running'");
  }
  Transaction transaction(db_);
  const std::string now = Now();
  InterruptEpisodes(run, now);
  db_.Prepare("UPDATE runs SET status = ?2, ended_at = ?3 WHERE id = ?1 AND status = 'running'")
      .BindInt(1, run.value)
      .BindText(2, ToString(status))
      .BindText(3, now)
      .Run();
  if (db_.Changes() != 1) {
    throw StorageError("run " + std::to_string(run.value) + " is not running (or unknown)");
  }
  transaction.Commit();
}

std::vector<StoredRun> RunStore::ListRuns() {
  Statement q = db_.Prepare("SELECT " + std::string(kRunColumns) + " FROM runs r ORDER BY r.id");
  std::vector<StoredRun> runs;
  while (q.Step()) runs.push_back(ReadRun(q));
  return runs;
}

std::optional<RunDetails> RunStore::GetRun(RunId run) {
  Statement q = db_.Prepare("SELECT " + std::string(kRunColumns) + " FROM runs r WHERE r.id = ?1");
  q.BindInt(1, run.value);
  if (!q.Step()) return std::nullopt;
  RunDetails details{ReadRun(q), {}};
  Statement e = db_.Prepare("SELECT " + std::string(kEpisodeColumns) +
                            " FROM episodes WHERE run_id = ?1 ORDER BY episode_index");
  e.BindInt(1, run.value);
  while (e.Step()) details.episodes.push_back(ReadEpisode(e));
  return details;
}

PruneResult RunStore::Prune(const RetentionPolicy& policy) {
  if (policy.keep_runs && *policy.keep_runs < 0) {
    throw StorageError("retention: the number of runs to keep must be >= 0, not " +
                       std::to_string(*policy.keep_runs));
  }
  if (policy.max_age_days && !(std::isfinite(*policy.max_age_days) && *policy.max_age_days >= 0)) {
    throw StorageError("retention: the age limit must be a finite number of days >= 0, not " +
                       std::to_string(*policy.max_age_days));
  }
  if (db_.read_only() && !policy.dry_run) {
    throw StorageError("cannot prune '" + path().string() + "': it is open read-only");
  }
  const auto file_bytes = [this] {
    return db_.QueryInt("PRAGMA page_count") * db_.QueryInt("PRAGMA page_size");
  };
  PruneResult result;
  result.file_bytes_before = file_bytes();
  result.file_bytes_after = result.file_bytes_before;
  if (!policy.keep_runs && !policy.max_age_days) return result;

  // Chosen and deleted under one write lock; a read-only dry run reads in one statement.
  std::optional<Transaction> transaction;
  if (!db_.read_only()) transaction.emplace(db_);
  {
    Statement doomed = db_.Prepare(R"sql(
WITH ended AS (
  SELECT id, coalesce(ended_at, started_at) AS ended,
         row_number() OVER (ORDER BY id DESC) AS newness
  FROM runs WHERE status <> 'running'
), doomed AS (
  SELECT id FROM ended
  WHERE (?1 IS NULL OR newness > ?1)
    AND (?2 IS NULL OR julianday(ended) < julianday(?3) - ?2)
)
SELECT d.id,
       (SELECT count(*) FROM episodes e WHERE e.run_id = d.id),
       (SELECT count(*) FROM decisions x JOIN episodes e ON e.id = x.episode_id
        WHERE e.run_id = d.id),
       (SELECT count(*) FROM map_snapshots m JOIN episodes e ON e.id = m.episode_id
        WHERE e.run_id = d.id)
FROM doomed d ORDER BY d.id
)sql");
    doomed.BindOptionalInt(1, policy.keep_runs);
    doomed.BindOptionalDouble(2, policy.max_age_days);
    doomed.BindText(3, Now());
    while (doomed.Step()) {
      result.runs.push_back(RunId{doomed.ColumnInt(0)});
      result.episodes += doomed.ColumnInt(1);
      result.decisions += doomed.ColumnInt(2);
      result.map_snapshots += doomed.ColumnInt(3);
    }
    if (policy.dry_run) return result;

    // Foreign keys cascade to episodes, robots, decisions, metrics and snapshots.
    Statement remove = db_.Prepare("DELETE FROM runs WHERE id = ?1");
    for (const RunId run : result.runs) {
      remove.Reset();
      remove.BindInt(1, run.value);
      remove.Run();
    }
  }  // VACUUM needs every statement of the connection finished
  transaction->Commit();
  if (policy.vacuum && !result.runs.empty()) {
    db_.Execute("VACUUM");
    CheckpointWal();  // the vacuum went through the WAL, which now holds the whole file
  }
  result.file_bytes_after = file_bytes();
  return result;
}

EpisodeId RunStore::BeginEpisode(RunId run, int index, uint64_t seed, std::string_view strategy,
                                 std::string_view world) {
  const auto text_or_null = [](std::string_view text) {
    return text.empty() ? std::nullopt : std::optional<std::string>(text);
  };
  Transaction transaction(db_);
  db_.Prepare(
         "INSERT INTO episodes (run_id, episode_index, seed, started_at, status, strategy, "
         "world) VALUES (?1, ?2, ?3, ?4, 'running', ?5, ?6)")
      .BindInt(1, run.value)
      .BindInt(2, index)
      .BindInt(3, SeedToSql(seed))
      .BindText(4, Now())
      .BindOptionalText(5, text_or_null(strategy))
      .BindOptionalText(6, text_or_null(world))
      .Run();
  const EpisodeId id{db_.LastInsertRowId()};
  transaction.Commit();
  return id;
}

void RunStore::EndEpisode(EpisodeId episode, const EpisodeTotals& totals) {
  if (totals.status == EpisodeStatus::kRunning) {
    throw StorageError("EndEpisode needs an end status, not 'running'");
  }
  Transaction transaction(db_);
  db_.Prepare(R"sql(
UPDATE episodes SET status = ?2, ended_at = ?3, steps = ?4, time_s = ?5, coverage = ?6,
                    overlap = ?7, path_m = ?8, true_coverage = ?9
WHERE id = ?1 AND status = 'running'
)sql")
      .BindInt(1, episode.value)
      .BindText(2, ToString(totals.status))
      .BindText(3, Now())
      .BindInt(4, totals.steps)
      .BindDouble(5, totals.time_s)
      .BindDouble(6, totals.coverage)
      .BindDouble(7, totals.overlap)
      .BindDouble(8, totals.path_m)
      .BindOptionalDouble(9, totals.true_coverage)
      .Run();
  if (db_.Changes() != 1) {
    throw StorageError("episode " + std::to_string(episode.value) + " is not running (or unknown)");
  }
  db_.Prepare("DELETE FROM episode_checkpoints WHERE episode_id = ?1")
      .BindInt(1, episode.value)
      .Run();
  transaction.Commit();
}

void RunStore::AmendStoppedEpisode(EpisodeId episode, const EpisodeTotals& totals) {
  Transaction transaction(db_);
  db_.Prepare(R"sql(
UPDATE episodes SET steps = ?2, time_s = ?3, overlap = ?4, path_m = ?5, true_coverage = ?6
WHERE id = ?1 AND status = 'stopped'
)sql")
      .BindInt(1, episode.value)
      .BindInt(2, totals.steps)
      .BindDouble(3, totals.time_s)
      .BindDouble(4, totals.overlap)
      .BindDouble(5, totals.path_m)
      .BindOptionalDouble(6, totals.true_coverage)
      .Run();
  if (db_.Changes() != 1) {
    throw StorageError("episode " + std::to_string(episode.value) + " is not stopped (or unknown)");
  }
  transaction.Commit();
}

std::optional<StoredEpisode> RunStore::GetEpisode(EpisodeId episode) {
  Statement q =
      db_.Prepare("SELECT " + std::string(kEpisodeColumns) + " FROM episodes WHERE id = ?1");
  q.BindInt(1, episode.value);
  if (!q.Step()) return std::nullopt;
  return ReadEpisode(q);
}

StoredRobotId RunStore::AddRobot(EpisodeId episode, int index, std::string_view name,
                                 const RobotSpec& spec, GoalFrame frame) {
  Transaction transaction(db_);
  db_.Prepare(
         "INSERT INTO robots (episode_id, robot_index, name, spec, frame) VALUES (?1, ?2, ?3, "
         "?4, ?5)")
      .BindInt(1, episode.value)
      .BindInt(2, index)
      .BindText(3, name)
      .BindText(4, SpecToJson(spec))
      .BindText(5, ToString(frame))
      .Run();
  const StoredRobotId id{db_.LastInsertRowId()};
  transaction.Commit();
  return id;
}

std::vector<StoredRobot> RunStore::ListRobots(EpisodeId episode) {
  Statement q = db_.Prepare(
      "SELECT id, robot_index, name, spec, frame FROM robots WHERE episode_id = ?1 "
      "ORDER BY robot_index");
  q.BindInt(1, episode.value);
  std::vector<StoredRobot> robots;
  while (q.Step()) {
    robots.push_back({StoredRobotId{q.ColumnInt(0)}, episode, static_cast<int>(q.ColumnInt(1)),
                      q.ColumnText(2), SpecFromJson(q.ColumnText(3), path()),
                      q.ColumnText(4) == "odom" ? GoalFrame::kOdom : GoalFrame::kMap});
  }
  return robots;
}

void RunStore::ThrowNotRecorded(std::string_view what, EpisodeId episode, int robot_index) {
  const auto stored = GetEpisode(episode);
  const std::string which = "episode " + std::to_string(episode.value);
  const std::string cannot = "cannot record " + std::string(what) + ": ";
  if (!stored) throw StorageError(cannot + "no " + which);
  if (stored->status != EpisodeStatus::kRunning) {
    throw StorageError(cannot + which + " is " + std::string(ToString(stored->status)));
  }
  throw StorageError(cannot + "robot " + std::to_string(robot_index) + " is not registered in " +
                     which);
}

void RunStore::RecordAlignment(EpisodeId episode, const StoredAlignment& a) {
  const OdomAlignment& e = a.alignment;
  RequireFinite(e.stamp_s, "alignment stamp");
  RequireFinite(e.map_from_odom.x, "alignment x");
  RequireFinite(e.map_from_odom.y, "alignment y");
  RequireFinite(e.map_from_odom.yaw, "alignment yaw");
  RequireFinite(e.score, "alignment score");
  RequireFinite(e.agreement, "alignment agreement");
  Transaction transaction(db_);
  // As RecordDecision: no row unless the robot is registered in the running episode.
  db_.Prepare(R"sql(
INSERT INTO alignments (episode_id, robot_id, stamp_s, revision, aligned, x, y, yaw, score,
                        agreement)
SELECT ?1, r.id, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10
FROM robots r JOIN episodes e ON e.id = r.episode_id
WHERE r.episode_id = ?1 AND r.robot_index = ?2 AND e.status = 'running'
)sql")
      .BindInt(1, episode.value)
      .BindInt(2, a.robot_index)
      .BindDouble(3, e.stamp_s)
      .BindInt(4, e.revision)
      .BindInt(5, e.aligned ? 1 : 0)
      .BindDouble(6, e.map_from_odom.x)
      .BindDouble(7, e.map_from_odom.y)
      .BindDouble(8, e.map_from_odom.yaw)
      .BindDouble(9, e.score)
      .BindDouble(10, e.agreement)
      .Run();
  if (db_.Changes() != 1) ThrowNotRecorded("an alignment", episode, a.robot_index);
  transaction.Commit();
}

std::vector<StoredAlignment> RunStore::ListAlignments(EpisodeId episode) {
  Statement q = db_.Prepare(R"sql(
SELECT r.robot_index, a.stamp_s, a.revision, a.aligned, a.x, a.y, a.yaw, a.score, a.agreement
FROM alignments a JOIN robots r ON r.id = a.robot_id
WHERE a.episode_id = ?1 ORDER BY a.stamp_s, a.revision, r.robot_index
)sql");
  q.BindInt(1, episode.value);
  std::vector<StoredAlignment> out;
  while (q.Step()) {
    StoredAlignment a;
    a.robot_index = static_cast<int>(q.ColumnInt(0));
    a.alignment.stamp_s = q.ColumnDouble(1);
    a.alignment.revision = static_cast<int>(q.ColumnInt(2));
    a.alignment.aligned = q.ColumnInt(3) != 0;
    a.alignment.map_from_odom = {q.ColumnDouble(4), q.ColumnDouble(5), q.ColumnDouble(6)};
    a.alignment.score = q.ColumnDouble(7);
    a.alignment.agreement = q.ColumnDouble(8);
    out.push_back(a);
  }
  return out;
}

NewDecision ToNewDecision(EpisodeId episode, int step, double stamp_s, const DecisionRecord& record,
                          const GridGeometry& geometry) {
  NewDecision d;
  d.episode = episode;
  d.robot_index = record.robot.value;
  d.step = step;
  d.stamp_s = stamp_s;
  d.pose = record.pose;
  d.target = record.target;
  d.cell_kind = record.cell.kind;
  d.cell = record.cell.polygon;
  d.cell_runs = record.cell.runs;
  if (record.cell.kind == CellKind::kGeodesic) d.cell_geometry = geometry;
  d.no_target = record.no_target;
  d.out_of_time = record.out_of_time;
  d.frame = record.frame;
  return d;
}

DecisionId RunStore::RecordDecision(const NewDecision& d) {
  RequireFinite(d.stamp_s, "decision stamp");
  RequireFinite(d.pose.x, "pose x");
  RequireFinite(d.pose.y, "pose y");
  RequireFinite(d.pose.yaw, "pose yaw");
  if (d.target) {
    RequireFinite(d.target->x, "target x");
    RequireFinite(d.target->y, "target y");
  }
  for (const Point2& p : d.cell) {
    RequireFinite(p.x, "cell vertex x");
    RequireFinite(p.y, "cell vertex y");
  }
  if (d.target && d.no_target != NoTargetReason::kNone) {
    throw StorageError("a decision with a target has no no-target reason, not '" +
                       std::string(ToString(d.no_target)) + "'");
  }
  const NoTargetReason reason =
      d.target || d.no_target != NoTargetReason::kNone ? d.no_target : NoTargetReason::kNoFrontier;
  const CellKind kind =
      d.cell_kind == CellKind::kNone && !d.cell.empty() ? CellKind::kEuclidean : d.cell_kind;
  if ((kind == CellKind::kEuclidean) != !d.cell.empty() ||
      (kind != CellKind::kGeodesic && !d.cell_runs.empty())) {
    throw StorageError("a decision's cell does not match its kind '" + std::string(ToString(kind)) +
                       "'");
  }
  std::optional<std::string> cell;
  if (kind == CellKind::kEuclidean) cell = CellToJson(d.cell);
  if (kind == CellKind::kGeodesic) cell = RunsToJson(d.cell_runs, d.cell_geometry);
  Transaction transaction(db_);
  // The robot's row is found by its index; no row is inserted when the robot is not registered
  // in the episode or the episode is not running.
  Statement insert = db_.Prepare(R"sql(
INSERT INTO decisions (episode_id, robot_id, step, stamp_s, pose_x, pose_y, pose_yaw,
                       target_x, target_y, cell, decided_at, no_target_reason, cell_kind,
                       out_of_time, frame)
SELECT ?1, r.id, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15
FROM robots r JOIN episodes e ON e.id = r.episode_id
WHERE r.episode_id = ?1 AND r.robot_index = ?2 AND e.status = 'running'
)sql");
  insert.BindInt(1, d.episode.value)
      .BindInt(2, d.robot_index)
      .BindInt(3, d.step)
      .BindDouble(4, d.stamp_s)
      .BindDouble(5, d.pose.x)
      .BindDouble(6, d.pose.y)
      .BindDouble(7, d.pose.yaw)
      .BindOptionalDouble(8, d.target ? std::optional(d.target->x) : std::nullopt)
      .BindOptionalDouble(9, d.target ? std::optional(d.target->y) : std::nullopt)
      .BindOptionalText(10, cell)
      .BindText(11, Now())
      .BindOptionalText(12, d.target ? std::nullopt : std::optional(std::string(ToString(reason))))
      .BindText(13, ToString(kind))
      .BindInt(14, d.out_of_time ? 1 : 0)
      .BindText(15, ToString(d.frame))
      .Run();
  if (db_.Changes() != 1) ThrowNotRecorded("a decision", d.episode, d.robot_index);
  const DecisionId id{db_.LastInsertRowId()};
  transaction.Commit();
  return id;
}

void RunStore::SetDecisionOutcome(DecisionId id, GoalStatus outcome, double stamp_s) {
  if (outcome == GoalStatus::kActive) {
    throw StorageError("a decision outcome cannot be 'active'");
  }
  RequireFinite(stamp_s, "outcome stamp");
  Transaction transaction(db_);
  db_.Prepare("UPDATE decisions SET outcome = ?2, outcome_stamp_s = ?3 WHERE id = ?1")
      .BindInt(1, id.value)
      .BindText(2, ToString(outcome))
      .BindDouble(3, stamp_s)
      .Run();
  if (db_.Changes() != 1) {
    throw StorageError("no decision " + std::to_string(id.value) + " to set the outcome of");
  }
  transaction.Commit();
}

std::vector<StoredDecision> RunStore::ListDecisions(EpisodeId episode) {
  Statement q = db_.Prepare(R"sql(
SELECT d.id, r.robot_index, r.name, d.step, d.stamp_s, d.pose_x, d.pose_y, d.pose_yaw,
       d.target_x, d.target_y, d.cell, d.outcome, d.outcome_stamp_s, d.decided_at,
       d.no_target_reason, d.cell_kind, d.out_of_time, d.frame
FROM decisions d JOIN robots r ON r.id = d.robot_id
WHERE d.episode_id = ?1 ORDER BY d.id
)sql");
  q.BindInt(1, episode.value);
  std::vector<StoredDecision> decisions;
  while (q.Step()) {
    StoredDecision d;
    d.id = DecisionId{q.ColumnInt(0)};
    d.episode = episode;
    d.robot_index = static_cast<int>(q.ColumnInt(1));
    d.robot_name = q.ColumnText(2);
    d.step = static_cast<int>(q.ColumnInt(3));
    d.stamp_s = q.ColumnDouble(4);
    d.pose = {q.ColumnDouble(5), q.ColumnDouble(6), q.ColumnDouble(7)};
    if (!q.IsNull(8)) d.target = Point2{q.ColumnDouble(8), q.ColumnDouble(9)};
    const std::string kind = q.ColumnText(15);
    d.cell_kind = ParseOrThrow(ParseCellKind(kind), kind, "decision cell kind");
    if (!q.IsNull(10)) {
      if (d.cell_kind == CellKind::kGeodesic) {
        RunsFromJson(q.ColumnText(10), path(), d);
      } else {
        d.cell = CellFromJson(q.ColumnText(10), path());
      }
    }
    if (const auto outcome = q.ColumnOptionalText(11)) {
      d.outcome = ParseOrThrow(ParseGoalStatus(*outcome), *outcome, "decision outcome");
    }
    d.outcome_stamp_s = q.ColumnOptionalDouble(12);
    d.decided_at = q.ColumnText(13);
    if (const auto reason = q.ColumnOptionalText(14)) {
      d.no_target = ParseOrThrow(ParseNoTargetReason(*reason), *reason, "no-target reason");
    }
    d.out_of_time = q.ColumnInt(16) != 0;
    const std::string frame = q.ColumnText(17);
    if (frame != "map" && frame != "odom") {
      throw StorageError("database " + path().string() + ": decision " +
                         std::to_string(d.id.value) + " has frame '" + frame +
                         "', neither 'map' nor 'odom'");
    }
    d.frame = frame == "odom" ? GoalFrame::kOdom : GoalFrame::kMap;
    decisions.push_back(std::move(d));
  }
  return decisions;
}

namespace {

// Throws the StorageError that says why no row was written for robot "robot_index" of
// "episode": the episode is unknown or the robot is not registered in it.
[[noreturn]] void ThrowUnregistered(RunStore& store, EpisodeId episode, int robot_index,
                                    std::string_view what) {
  const std::string which = "episode " + std::to_string(episode.value);
  if (!store.GetEpisode(episode))
    throw StorageError("cannot record a " + std::string(what) + ": no " + which);
  throw StorageError("cannot record a " + std::string(what) + ": robot " +
                     std::to_string(robot_index) + " is not registered in " + which);
}

}  // namespace

void RunStore::RecordPoses(EpisodeId episode, std::span<const NewPose> poses) {
  for (const NewPose& p : poses) {
    RequireFinite(p.stamp_s, "pose stamp");
    RequireFinitePose(p.pose, "pose");
  }
  Transaction transaction(db_);
  Statement insert = db_.Prepare(R"sql(
INSERT INTO poses (episode_id, robot_id, stamp_s, x, y, yaw)
SELECT ?1, r.id, ?3, ?4, ?5, ?6 FROM robots r WHERE r.episode_id = ?1 AND r.robot_index = ?2
ON CONFLICT (episode_id, robot_id, stamp_s) DO UPDATE SET
  x = excluded.x, y = excluded.y, yaw = excluded.yaw
)sql");
  for (const NewPose& p : poses) {
    insert.Reset();
    insert.BindInt(1, episode.value)
        .BindInt(2, p.robot_index)
        .BindDouble(3, p.stamp_s)
        .BindDouble(4, p.pose.x)
        .BindDouble(5, p.pose.y)
        .BindDouble(6, p.pose.yaw)
        .Run();
    if (db_.Changes() != 1) ThrowUnregistered(*this, episode, p.robot_index, "pose");
  }
  transaction.Commit();
}

std::vector<StoredPose> RunStore::ListPoses(EpisodeId episode) {
  Statement q = db_.Prepare(R"sql(
SELECT p.robot_id, p.stamp_s, p.x, p.y, p.yaw
FROM poses p JOIN robots r ON r.id = p.robot_id
WHERE p.episode_id = ?1 ORDER BY r.robot_index, p.stamp_s
)sql");
  q.BindInt(1, episode.value);
  std::vector<StoredPose> poses;
  while (q.Step()) {
    poses.push_back({StoredRobotId{q.ColumnInt(0)},
                     q.ColumnDouble(1),
                     {q.ColumnDouble(2), q.ColumnDouble(3), q.ColumnDouble(4)}});
  }
  return poses;
}

void RunStore::RecordScan(EpisodeId episode, const NewScan& scan) {
  RecordScans(episode, std::span<const NewScan>(&scan, 1));
}

void RunStore::RecordScans(EpisodeId episode, std::span<const NewScan> scans) {
  for (const NewScan& s : scans) {
    RequireFinite(s.stamp_s, "scan stamp");
    RequireFinitePose(s.pose, "scan pose");
    RequireFinite(s.scan.angle_min, "scan angle_min");
    RequireFinite(s.scan.angle_increment, "scan angle_increment");
    RequireFinite(s.scan.range_min, "scan range_min");
    RequireFinite(s.scan.range_max, "scan range_max");
  }
  Transaction transaction(db_);
  Statement insert = db_.Prepare(R"sql(
INSERT INTO scans (episode_id, robot_id, stamp_s, pose_x, pose_y, pose_yaw, angle_min,
                   angle_increment, range_min, range_max, beams, encoding, ranges)
SELECT ?1, r.id, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, 'u16_mm', ?12
FROM robots r WHERE r.episode_id = ?1 AND r.robot_index = ?2
ON CONFLICT (episode_id, robot_id, stamp_s) DO UPDATE SET
  pose_x = excluded.pose_x, pose_y = excluded.pose_y, pose_yaw = excluded.pose_yaw,
  angle_min = excluded.angle_min, angle_increment = excluded.angle_increment,
  range_min = excluded.range_min, range_max = excluded.range_max, beams = excluded.beams,
  encoding = excluded.encoding, ranges = excluded.ranges
)sql");
  for (const NewScan& s : scans) {
    insert.Reset();
    insert.BindInt(1, episode.value)
        .BindInt(2, s.robot_index)
        .BindDouble(3, s.stamp_s)
        .BindDouble(4, s.pose.x)
        .BindDouble(5, s.pose.y)
        .BindDouble(6, s.pose.yaw)
        .BindDouble(7, s.scan.angle_min)
        .BindDouble(8, s.scan.angle_increment)
        .BindDouble(9, s.scan.range_min)
        .BindDouble(10, s.scan.range_max)
        .BindInt(11, static_cast<int64_t>(s.scan.ranges.size()))
        .BindBlob(12, EncodeRanges(s.scan.ranges))
        .Run();
    if (db_.Changes() != 1) ThrowUnregistered(*this, episode, s.robot_index, "scan");
  }
  transaction.Commit();
}

std::vector<StoredScan> RunStore::ListScans(EpisodeId episode) {
  Statement q = db_.Prepare(R"sql(
SELECT s.robot_id, s.stamp_s, s.pose_x, s.pose_y, s.pose_yaw, s.angle_min, s.angle_increment,
       s.range_min, s.range_max, s.beams, s.encoding, s.ranges
FROM scans s JOIN robots r ON r.id = s.robot_id
WHERE s.episode_id = ?1 ORDER BY r.robot_index, s.stamp_s
)sql");
  q.BindInt(1, episode.value);
  std::vector<StoredScan> scans;
  while (q.Step()) {
    StoredScan s;
    s.robot = StoredRobotId{q.ColumnInt(0)};
    s.stamp_s = q.ColumnDouble(1);
    s.pose = {q.ColumnDouble(2), q.ColumnDouble(3), q.ColumnDouble(4)};
    s.scan.angle_min = q.ColumnDouble(5);
    s.scan.angle_increment = q.ColumnDouble(6);
    s.scan.range_min = q.ColumnDouble(7);
    s.scan.range_max = q.ColumnDouble(8);
    const std::vector<uint8_t> bytes = q.ColumnBlob(11);
    if (q.ColumnText(10) != "u16_mm" || bytes.size() != 2 * static_cast<size_t>(q.ColumnInt(9))) {
      throw StorageError("malformed scan of episode " + std::to_string(episode.value) + " at " +
                         std::to_string(s.stamp_s) + " s in '" + path().string() + "'");
    }
    s.scan.ranges = DecodeRanges(bytes);
    scans.push_back(std::move(s));
  }
  return scans;
}

void RunStore::RecordStepMetrics(EpisodeId episode, const StepMetrics& m) {
  RequireFinite(m.stamp_s, "metrics stamp");
  RequireFinite(m.coverage, "coverage");
  RequireFinite(m.explored_m2, "explored area");
  if (m.true_coverage) RequireFinite(*m.true_coverage, "true coverage");
  Transaction transaction(db_);
  db_.Prepare(R"sql(
INSERT INTO step_metrics (episode_id, step, stamp_s, coverage, explored_m2, true_coverage,
                          recorded_at)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)
ON CONFLICT (episode_id, step) DO UPDATE SET
  stamp_s = excluded.stamp_s, coverage = excluded.coverage, explored_m2 = excluded.explored_m2,
  true_coverage = excluded.true_coverage, recorded_at = excluded.recorded_at
)sql")
      .BindInt(1, episode.value)
      .BindInt(2, m.step)
      .BindDouble(3, m.stamp_s)
      .BindDouble(4, m.coverage)
      .BindDouble(5, m.explored_m2)
      .BindOptionalDouble(6, m.true_coverage)
      .BindText(7, Now())
      .Run();
  transaction.Commit();
}

std::vector<StepMetrics> RunStore::ListStepMetrics(EpisodeId episode) {
  Statement q = db_.Prepare(
      "SELECT step, stamp_s, coverage, explored_m2, true_coverage FROM step_metrics "
      "WHERE episode_id = ?1 ORDER BY step");
  q.BindInt(1, episode.value);
  std::vector<StepMetrics> metrics;
  while (q.Step()) {
    metrics.push_back({static_cast<int>(q.ColumnInt(0)), q.ColumnDouble(1), q.ColumnDouble(2),
                       q.ColumnDouble(3), q.ColumnOptionalDouble(4)});
  }
  return metrics;
}

bool RunStore::SaveMapSnapshot(EpisodeId episode, int step, const OccupancyGrid& grid) {
  const GridGeometry& g = grid.geometry();
  const std::span<const uint8_t> cells(reinterpret_cast<const uint8_t*>(grid.data().data()),
                                       grid.data().size());
  const uint32_t crc = CellsCrc32(cells);
  const std::vector<uint8_t> compressed = CompressCells(cells);
  Transaction transaction(db_);
  // The map the episode had at "step" so far: unchanged, nothing is written. Equal geometry and
  // CRC make equal cells all but certain; the bytes decide.
  Statement previous = db_.Prepare(R"sql(
SELECT encoding, data FROM map_snapshots
WHERE episode_id = ?1 AND step <= ?2
  AND resolution = ?3 AND origin_x = ?4 AND origin_y = ?5 AND width = ?6 AND height = ?7
  AND (cells_crc32 IS NULL OR cells_crc32 = ?8)
  AND step = (SELECT max(step) FROM map_snapshots WHERE episode_id = ?1 AND step <= ?2)
)sql");
  previous.BindInt(1, episode.value)
      .BindInt(2, step)
      .BindDouble(3, g.resolution())
      .BindDouble(4, g.origin().x)
      .BindDouble(5, g.origin().y)
      .BindInt(6, g.width())
      .BindInt(7, g.height())
      .BindInt(8, crc);
  if (previous.Step()) {
    // Equal compressed bytes are equal cells (decompressing is a function), and cheaper to
    // compare than to inflate. The same cells compressed by another zlib build may differ:
    // they are then stored again, which is harmless.
    const std::vector<uint8_t> stored = previous.ColumnBlob(1);
    const std::span<const uint8_t> mine = previous.ColumnText(0) == "raw" ? cells : compressed;
    if (std::equal(stored.begin(), stored.end(), mine.begin(), mine.end())) {
      return false;  // the transaction wrote nothing
    }
  }
  db_.Prepare(R"sql(
INSERT INTO map_snapshots (episode_id, step, resolution, origin_x, origin_y, width, height,
                           created_at, encoding, cells_crc32, data)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, 'zlib', ?9, ?10)
ON CONFLICT (episode_id, step) DO UPDATE SET
  resolution = excluded.resolution, origin_x = excluded.origin_x, origin_y = excluded.origin_y,
  width = excluded.width, height = excluded.height, created_at = excluded.created_at,
  encoding = excluded.encoding, cells_crc32 = excluded.cells_crc32, data = excluded.data
)sql")
      .BindInt(1, episode.value)
      .BindInt(2, step)
      .BindDouble(3, g.resolution())
      .BindDouble(4, g.origin().x)
      .BindDouble(5, g.origin().y)
      .BindInt(6, g.width())
      .BindInt(7, g.height())
      .BindText(8, Now())
      .BindInt(9, crc)
      .BindBlob(10, compressed)
      .Run();
  transaction.Commit();
  return true;
}

std::optional<MapSnapshot> RunStore::LoadMapSnapshot(EpisodeId episode, std::optional<int> step) {
  Statement q = db_.Prepare(R"sql(
SELECT step, resolution, origin_x, origin_y, width, height, encoding, cells_crc32, data
FROM map_snapshots
WHERE episode_id = ?1 AND (?2 IS NULL OR step <= ?2)
ORDER BY step DESC LIMIT 1
)sql");
  q.BindInt(1, episode.value);
  q.BindOptionalInt(2, step ? std::optional<int64_t>(*step) : std::nullopt);
  if (!q.Step()) return std::nullopt;
  const int stored_step = static_cast<int>(q.ColumnInt(0));
  const GridGeometry geometry(
      q.ColumnDouble(1), Point2{q.ColumnDouble(2), q.ColumnDouble(3)},
      GridSize{static_cast<int>(q.ColumnInt(4)), static_cast<int>(q.ColumnInt(5))});
  const std::string encoding = q.ColumnText(6);
  const std::optional<int64_t> crc = q.ColumnOptionalInt(7);
  const std::string which = "map snapshot of episode " + std::to_string(episode.value) +
                            " at step " + std::to_string(stored_step) + " in '" + path().string() +
                            "'";
  const size_t cell_count = static_cast<size_t>(geometry.cell_count());
  std::vector<uint8_t> bytes;
  if (encoding == "raw") {
    bytes = q.ColumnBlob(8);
  } else if (encoding == "zlib") {
    try {
      bytes = DecompressCells(q.ColumnBlob(8), cell_count);
    } catch (const StorageError& e) {
      throw StorageError(which + " is corrupt: " + e.what());
    }
  } else {
    throw StorageError(which + " has an unknown encoding '" + encoding + "'");
  }
  if (bytes.size() != cell_count) throw StorageError(which + " has the wrong number of cells");
  if (crc && *crc != static_cast<int64_t>(CellsCrc32(bytes))) {
    throw StorageError(which + " does not match its CRC-32: it is corrupt");
  }
  std::vector<int8_t> cells(bytes.size());
  if (!bytes.empty()) std::memcpy(cells.data(), bytes.data(), bytes.size());
  return MapSnapshot{stored_step, OccupancyGrid(geometry, std::move(cells))};
}

std::vector<int> RunStore::ListMapSnapshotSteps(EpisodeId episode) {
  Statement q = db_.Prepare("SELECT step FROM map_snapshots WHERE episode_id = ?1 ORDER BY step");
  q.BindInt(1, episode.value);
  std::vector<int> steps;
  while (q.Step()) steps.push_back(static_cast<int>(q.ColumnInt(0)));
  return steps;
}

CheckpointId RunStore::SaveCheckpoint(const NewCheckpoint& c, std::span<const uint8_t> bytes) {
  RequireJson(c.config_json, "checkpoint config");
  const std::string sha256 = Sha256Hex(bytes);
  Transaction transaction(db_);
  db_.Prepare(R"sql(
INSERT INTO checkpoints (name, algo, episode, run_id, created_at, config, size, sha256, blob)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)
)sql")
      .BindText(1, c.name)
      .BindText(2, c.algo)
      .BindInt(3, c.episode)
      .BindOptionalInt(4, c.run ? std::optional<int64_t>(c.run->value) : std::nullopt)
      .BindText(5, Now())
      .BindText(6, c.config_json)
      .BindInt(7, static_cast<int64_t>(bytes.size()))
      .BindText(8, sha256)
      .BindBlob(9, bytes)
      .Run();
  const CheckpointId id{db_.LastInsertRowId()};
  transaction.Commit();
  return id;
}

std::optional<Checkpoint> RunStore::LoadCheckpoint(CheckpointId id) {
  Statement q = db_.Prepare("SELECT " + std::string(kCheckpointColumns) +
                            ", blob FROM checkpoints WHERE id = ?1");
  q.BindInt(1, id.value);
  if (!q.Step()) return std::nullopt;
  return ReadCheckpoint(q, path());
}

std::optional<Checkpoint> RunStore::LoadLatestCheckpoint(std::string_view name) {
  Statement q = db_.Prepare("SELECT " + std::string(kCheckpointColumns) +
                            ", blob FROM checkpoints WHERE name = ?1 ORDER BY id DESC LIMIT 1");
  q.BindText(1, name);
  if (!q.Step()) return std::nullopt;
  return ReadCheckpoint(q, path());
}

std::vector<CheckpointInfo> RunStore::ListCheckpoints() {
  Statement q =
      db_.Prepare("SELECT " + std::string(kCheckpointColumns) + " FROM checkpoints ORDER BY id");
  std::vector<CheckpointInfo> checkpoints;
  while (q.Step()) checkpoints.push_back(ReadCheckpointInfo(q));
  return checkpoints;
}

void RunStore::SaveEpisodeCheckpoint(EpisodeId episode, int round, std::span<const uint8_t> state,
                                     std::optional<std::span<const uint8_t>> map) {
  if (round < 0) throw StorageError("episode checkpoint: negative round " + std::to_string(round));
  Transaction transaction(db_);
  Statement running = db_.Prepare("SELECT status FROM episodes WHERE id = ?1");
  running.BindInt(1, episode.value);
  if (!running.Step() || running.ColumnText(0) != "running") {
    throw StorageError("episode checkpoint: episode " + std::to_string(episode.value) +
                       " is not running (or unknown)");
  }
  const std::string now = Now();
  const std::vector<uint8_t> packed_state = CompressCells(state);
  db_.Prepare(R"sql(
INSERT INTO episode_checkpoints (episode_id, round, saved_at, state_bytes, state)
VALUES (?1, ?2, ?3, ?4, ?5)
ON CONFLICT (episode_id) DO UPDATE SET
  round = excluded.round, saved_at = excluded.saved_at, state_bytes = excluded.state_bytes,
  state = excluded.state
)sql")
      .BindInt(1, episode.value)
      .BindInt(2, round)
      .BindText(3, now)
      .BindInt(4, static_cast<int64_t>(state.size()))
      .BindBlob(5, packed_state)
      .Run();
  if (map) {
    const std::vector<uint8_t> packed_map = CompressCells(*map);
    db_.Prepare(R"sql(
UPDATE episode_checkpoints SET map_round = ?2, map_saved_at = ?3, map_bytes = ?4, map = ?5
WHERE episode_id = ?1
)sql")
        .BindInt(1, episode.value)
        .BindInt(2, round)
        .BindText(3, now)
        .BindInt(4, static_cast<int64_t>(map->size()))
        .BindBlob(5, packed_map)
        .Run();
  }
  transaction.Commit();
}

std::optional<EpisodeCheckpoint> RunStore::LoadEpisodeCheckpoint(EpisodeId episode) {
  Statement q = db_.Prepare(R"sql(
SELECT round, saved_at, state_bytes, state, map_round, map_bytes, map
FROM episode_checkpoints WHERE episode_id = ?1
)sql");
  q.BindInt(1, episode.value);
  if (!q.Step()) return std::nullopt;
  EpisodeCheckpoint c;
  c.episode = episode;
  c.round = static_cast<int>(q.ColumnInt(0));
  c.saved_at = q.ColumnText(1);
  const auto unpack = [&](int size_column, int blob_column, const char* what) {
    const int64_t size = q.ColumnInt(size_column);
    try {
      return DecompressCells(q.ColumnBlob(blob_column), static_cast<size_t>(size));
    } catch (const StorageError& e) {
      throw StorageError("episode checkpoint of episode " + std::to_string(episode.value) +
                         ": its " + what + " is damaged (" + e.what() + ")");
    }
  };
  c.state = unpack(2, 3, "state");
  if (!q.IsNull(4)) {
    c.map_round = static_cast<int>(q.ColumnInt(4));
    c.map = unpack(5, 6, "map");
  }
  return c;
}

std::optional<ResumableEpisode> RunStore::FindResumableEpisode() {
  Statement q = db_.Prepare(R"sql(
SELECT e.id, e.run_id FROM episodes e
JOIN runs r ON r.id = e.run_id
JOIN episode_checkpoints c ON c.episode_id = e.id
WHERE e.status = 'running' AND r.status = 'running'
ORDER BY c.saved_at DESC, e.id DESC LIMIT 1
)sql");
  if (!q.Step()) return std::nullopt;
  const EpisodeId episode{q.ColumnInt(0)};
  ResumableEpisode r;
  r.run = RunId{q.ColumnInt(1)};
  r.episode = GetEpisode(episode).value();
  r.checkpoint = LoadEpisodeCheckpoint(episode).value();
  return r;
}

void RunStore::CheckpointWal() {
  if (db_.read_only()) return;
  db_.Prepare("PRAGMA wal_checkpoint(TRUNCATE)").Run();
}

// ---- Fault injection for tests (issue 9): see RunStore::InjectFaultForTesting.
void RunStore::InjectFaultForTesting(StorageFault fault) {
  if (fault_lock_for_testing_) {
    fault_lock_for_testing_->Execute("ROLLBACK");
    fault_lock_for_testing_.reset();
  }
  if (fault_max_page_count_for_testing_) {
    db_.QueryInt("PRAGMA max_page_count = " + std::to_string(*fault_max_page_count_for_testing_));
    fault_max_page_count_for_testing_.reset();
  }
  db_.Execute("PRAGMA query_only = 0");
  switch (fault) {
    case StorageFault::kNone:
      return;
    case StorageFault::kDiskFull: {
      fault_max_page_count_for_testing_ = db_.QueryInt("PRAGMA max_page_count");
      const int64_t pages = db_.QueryInt("PRAGMA page_count");
      db_.QueryInt("PRAGMA max_page_count = " + std::to_string(pages));
      return;
    }
    case StorageFault::kReadOnly:
      db_.Execute("PRAGMA query_only = 1");
      return;
    case StorageFault::kLocked:
      fault_lock_for_testing_.emplace(db_.path(), DatabaseOptions{.busy_timeout_ms = 5000});
      fault_lock_for_testing_->Execute("BEGIN EXCLUSIVE");
      return;
  }
}
// ---- End of fault injection.

}  // namespace vorex
