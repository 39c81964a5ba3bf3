#include "storage/schema.h"

#include <array>
#include <cassert>
#include <string>

namespace vorex {
namespace {

// Version 1. Keep storage/SCHEMA.md in step with every change; never edit a released
// migration, add a new one.
constexpr std::string_view kSchemaV1 = R"sql(
CREATE TABLE runs (
  id          INTEGER PRIMARY KEY,
  started_at  TEXT NOT NULL,
  ended_at    TEXT,
  strategy    TEXT NOT NULL,
  world       TEXT NOT NULL,
  config      TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(config)),
  host        TEXT NOT NULL,
  status      TEXT NOT NULL DEFAULT 'running'
              CHECK (status IN ('running', 'finished', 'interrupted'))
);

CREATE TABLE episodes (
  id             INTEGER PRIMARY KEY,
  run_id         INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  episode_index  INTEGER NOT NULL CHECK (episode_index >= 0),
  seed           INTEGER NOT NULL,
  started_at     TEXT NOT NULL,
  ended_at       TEXT,
  status         TEXT NOT NULL DEFAULT 'running'
                 CHECK (status IN ('running', 'success', 'step_cap', 'time_cap', 'no_frontier',
                                   'interrupted')),
  steps          INTEGER,
  time_s         REAL,
  coverage       REAL,
  overlap        REAL,
  path_m         REAL,
  true_coverage  REAL,
  UNIQUE (run_id, episode_index)
);

CREATE TABLE robots (
  id           INTEGER PRIMARY KEY,
  episode_id   INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  robot_index  INTEGER NOT NULL CHECK (robot_index >= 0),
  name         TEXT NOT NULL,
  spec         TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(spec)),
  UNIQUE (episode_id, robot_index),
  UNIQUE (id, episode_id)
);

CREATE TABLE decisions (
  id               INTEGER PRIMARY KEY,
  episode_id       INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  robot_id         INTEGER NOT NULL,
  step             INTEGER NOT NULL,
  stamp_s          REAL NOT NULL,
  pose_x           REAL NOT NULL,
  pose_y           REAL NOT NULL,
  pose_yaw         REAL NOT NULL,
  target_x         REAL,
  target_y         REAL,
  cell             TEXT CHECK (cell IS NULL OR json_valid(cell)),
  outcome          TEXT CHECK (outcome IS NULL OR
                               outcome IN ('reached', 'unreachable', 'blocked', 'timed_out')),
  outcome_stamp_s  REAL,
  decided_at       TEXT NOT NULL,
  CHECK ((target_x IS NULL) = (target_y IS NULL)),
  FOREIGN KEY (robot_id, episode_id) REFERENCES robots(id, episode_id) ON DELETE CASCADE
);
CREATE INDEX decisions_by_episode ON decisions(episode_id, step);
CREATE INDEX decisions_by_robot ON decisions(robot_id, episode_id);

CREATE TABLE step_metrics (
  episode_id     INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  step           INTEGER NOT NULL,
  stamp_s        REAL NOT NULL,
  coverage       REAL NOT NULL,
  explored_m2    REAL NOT NULL,
  true_coverage  REAL,
  recorded_at    TEXT NOT NULL,
  PRIMARY KEY (episode_id, step)
) WITHOUT ROWID;

CREATE TABLE map_snapshots (
  id          INTEGER PRIMARY KEY,
  episode_id  INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  step        INTEGER NOT NULL,
  resolution  REAL NOT NULL CHECK (resolution > 0),
  origin_x    REAL NOT NULL,
  origin_y    REAL NOT NULL,
  width       INTEGER NOT NULL CHECK (width >= 0),
  height      INTEGER NOT NULL CHECK (height >= 0),
  created_at  TEXT NOT NULL,
  data        BLOB NOT NULL CHECK (typeof(data) = 'blob' AND length(data) = width * height),
  UNIQUE (episode_id, step)
);

CREATE TABLE checkpoints (
  id          INTEGER PRIMARY KEY,
  name        TEXT NOT NULL,
  algo        TEXT NOT NULL,
  episode     INTEGER NOT NULL,
  run_id      INTEGER REFERENCES runs(id) ON DELETE SET NULL,
  created_at  TEXT NOT NULL,
  config      TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(config)),
  size        INTEGER NOT NULL,
  sha256      TEXT NOT NULL CHECK (length(sha256) = 64),
  blob        BLOB NOT NULL CHECK (typeof(blob) = 'blob' AND length(blob) = size)
);
CREATE INDEX checkpoints_by_name ON checkpoints(name, id);
CREATE INDEX checkpoints_by_run ON checkpoints(run_id);
)sql";

// Version 2: episodes may end "stalled"; map snapshots are stored compressed ('zlib') with the
// CRC-32 of their cells, so that an unchanged map is cheaply recognised and not stored again.
// Snapshots of version 1 stay as they are ('raw', no CRC). A CHECK constraint cannot be altered in
// SQLite, so both tables are rebuilt (https://sqlite.org/lang_altertable.html, "other kinds of
// table schema changes"); EnsureSchema runs migrations with foreign keys off and checks them before
// commit.
constexpr std::string_view kSchemaV2 = R"sql(
CREATE TABLE episodes_v2 (
  id             INTEGER PRIMARY KEY,
  run_id         INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  episode_index  INTEGER NOT NULL CHECK (episode_index >= 0),
  seed           INTEGER NOT NULL,
  started_at     TEXT NOT NULL,
  ended_at       TEXT,
  status         TEXT NOT NULL DEFAULT 'running'
                 CHECK (status IN ('running', 'success', 'step_cap', 'time_cap', 'no_frontier',
                                   'interrupted', 'stalled')),
  steps          INTEGER,
  time_s         REAL,
  coverage       REAL,
  overlap        REAL,
  path_m         REAL,
  true_coverage  REAL,
  UNIQUE (run_id, episode_index)
);
INSERT INTO episodes_v2 (id, run_id, episode_index, seed, started_at, ended_at, status, steps,
                         time_s, coverage, overlap, path_m, true_coverage)
SELECT id, run_id, episode_index, seed, started_at, ended_at, status, steps, time_s, coverage,
       overlap, path_m, true_coverage
FROM episodes;
DROP TABLE episodes;
ALTER TABLE episodes_v2 RENAME TO episodes;

CREATE TABLE map_snapshots_v2 (
  id            INTEGER PRIMARY KEY,
  episode_id    INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  step          INTEGER NOT NULL,
  resolution    REAL NOT NULL CHECK (resolution > 0),
  origin_x      REAL NOT NULL,
  origin_y      REAL NOT NULL,
  width         INTEGER NOT NULL CHECK (width >= 0),
  height        INTEGER NOT NULL CHECK (height >= 0),
  created_at    TEXT NOT NULL,
  encoding      TEXT NOT NULL DEFAULT 'raw' CHECK (encoding IN ('raw', 'zlib')),
  cells_crc32   INTEGER CHECK (cells_crc32 IS NULL OR cells_crc32 BETWEEN 0 AND 4294967295),
  data          BLOB NOT NULL CHECK (typeof(data) = 'blob' AND
                                     (encoding <> 'raw' OR length(data) = width * height)),
  UNIQUE (episode_id, step)
);
INSERT INTO map_snapshots_v2 (id, episode_id, step, resolution, origin_x, origin_y, width,
                              height, created_at, encoding, cells_crc32, data)
SELECT id, episode_id, step, resolution, origin_x, origin_y, width, height, created_at, 'raw',
       NULL, data
FROM map_snapshots;
DROP TABLE map_snapshots;
ALTER TABLE map_snapshots_v2 RENAME TO map_snapshots;
)sql";

// Version 3: what a viewer needs to replay an episode. The pose stream of every robot ("poses",
// every observation's pose or one per configurable interval) and, optionally, its scans
// ("scans", ranges as little-endian uint16 millimetres); and, for runs that mix strategies or
// worlds (`vorex eval --db`), each episode's own strategy and world (NULL: the run's). New
// tables and added columns only: nothing existing is rebuilt.
constexpr std::string_view kSchemaV3 = R"sql(
ALTER TABLE episodes ADD COLUMN strategy TEXT;
ALTER TABLE episodes ADD COLUMN world TEXT;

CREATE TABLE poses (
  episode_id  INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  robot_id    INTEGER NOT NULL,
  stamp_s     REAL NOT NULL,
  x           REAL NOT NULL,
  y           REAL NOT NULL,
  yaw         REAL NOT NULL,
  PRIMARY KEY (episode_id, robot_id, stamp_s),
  FOREIGN KEY (robot_id, episode_id) REFERENCES robots(id, episode_id) ON DELETE CASCADE
) WITHOUT ROWID;

CREATE TABLE scans (
  id               INTEGER PRIMARY KEY,
  episode_id       INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  robot_id         INTEGER NOT NULL,
  stamp_s          REAL NOT NULL,
  pose_x           REAL NOT NULL,
  pose_y           REAL NOT NULL,
  pose_yaw         REAL NOT NULL,
  angle_min        REAL NOT NULL,
  angle_increment  REAL NOT NULL,
  range_min        REAL NOT NULL,
  range_max        REAL NOT NULL,
  beams            INTEGER NOT NULL CHECK (beams >= 0),
  encoding         TEXT NOT NULL CHECK (encoding IN ('u16_mm')),
  ranges           BLOB NOT NULL CHECK (typeof(ranges) = 'blob' AND length(ranges) = 2 * beams),
  UNIQUE (episode_id, robot_id, stamp_s),
  FOREIGN KEY (robot_id, episode_id) REFERENCES robots(id, episode_id) ON DELETE CASCADE
);
)sql";

// Version 4: the decision record's no-target reason, the kind of its cell (and its geodesic
// form in "cell"), and whether it ran out of its time budget. Earlier rows: a stored cell was
// the Euclidean polygon vorexd computed; a decision without a target had found no frontier (no
// other reason existed).
constexpr std::string_view kSchemaV4 = R"sql(
ALTER TABLE decisions ADD COLUMN no_target_reason TEXT
  CHECK (no_target_reason IS NULL OR
         no_target_reason IN ('done', 'no_frontier', 'out_of_time', 'paused', 'stopped',
                              'out_of_service', 'returned_home'));
ALTER TABLE decisions ADD COLUMN cell_kind TEXT NOT NULL DEFAULT 'none'
  CHECK (cell_kind IN ('none', 'geodesic', 'euclidean'));
ALTER TABLE decisions ADD COLUMN out_of_time INTEGER NOT NULL DEFAULT 0
  CHECK (out_of_time IN (0, 1));
UPDATE decisions SET cell_kind = 'euclidean' WHERE cell IS NOT NULL;
UPDATE decisions SET no_target_reason = 'no_frontier' WHERE target_x IS NULL;
)sql";

// Version 5: episodes may end "stopped" (an operator stopped them, issue 12). The CHECK
// constraint cannot be altered, so the table is rebuilt as in version 2, its columns (those of
// version 3 included) kept as they are.
constexpr std::string_view kSchemaV5 = R"sql(
CREATE TABLE episodes_v5 (
  id             INTEGER PRIMARY KEY,
  run_id         INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  episode_index  INTEGER NOT NULL CHECK (episode_index >= 0),
  seed           INTEGER NOT NULL,
  started_at     TEXT NOT NULL,
  ended_at       TEXT,
  status         TEXT NOT NULL DEFAULT 'running'
                 CHECK (status IN ('running', 'success', 'step_cap', 'time_cap', 'no_frontier',
                                   'interrupted', 'stalled', 'stopped')),
  steps          INTEGER,
  time_s         REAL,
  coverage       REAL,
  overlap        REAL,
  path_m         REAL,
  true_coverage  REAL,
  strategy       TEXT,
  world          TEXT,
  UNIQUE (run_id, episode_index)
);
INSERT INTO episodes_v5 (id, run_id, episode_index, seed, started_at, ended_at, status, steps,
                         time_s, coverage, overlap, path_m, true_coverage, strategy, world)
SELECT id, run_id, episode_index, seed, started_at, ended_at, status, steps, time_s, coverage,
       overlap, path_m, true_coverage, strategy, world
FROM episodes;
DROP TABLE episodes;
ALTER TABLE episodes_v5 RENAME TO episodes;
)sql";

// Version 6: episodes may end "returned_home" (an operator's return home brought every robot
// back before exploration was over, issue 12). Rebuilt as in version 5, its columns kept.
constexpr std::string_view kSchemaV6 = R"sql(
CREATE TABLE episodes_v6 (
  id             INTEGER PRIMARY KEY,
  run_id         INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  episode_index  INTEGER NOT NULL CHECK (episode_index >= 0),
  seed           INTEGER NOT NULL,
  started_at     TEXT NOT NULL,
  ended_at       TEXT,
  status         TEXT NOT NULL DEFAULT 'running'
                 CHECK (status IN ('running', 'success', 'step_cap', 'time_cap', 'no_frontier',
                                   'interrupted', 'stalled', 'stopped', 'returned_home')),
  steps          INTEGER,
  time_s         REAL,
  coverage       REAL,
  overlap        REAL,
  path_m         REAL,
  true_coverage  REAL,
  strategy       TEXT,
  world          TEXT,
  UNIQUE (run_id, episode_index)
);
INSERT INTO episodes_v6 (id, run_id, episode_index, seed, started_at, ended_at, status, steps,
                         time_s, coverage, overlap, path_m, true_coverage, strategy, world)
SELECT id, run_id, episode_index, seed, started_at, ended_at, status, steps, time_s, coverage,
       overlap, path_m, true_coverage, strategy, world
FROM episodes;
DROP TABLE episodes;
ALTER TABLE episodes_v6 RENAME TO episodes;
)sql";

// Version 7: vorexd's checkpoint of each open episode (issue 12: a restarted daemon resumes
// it). One row per episode, replaced as the episode goes on and deleted when it ends.
constexpr std::string_view kSchemaV7 = R"sql(
CREATE TABLE episode_checkpoints (
  episode_id    INTEGER PRIMARY KEY REFERENCES episodes(id) ON DELETE CASCADE,
  round         INTEGER NOT NULL CHECK (round >= 0),
  saved_at      TEXT NOT NULL,
  state_bytes   INTEGER NOT NULL CHECK (state_bytes >= 0),
  state         BLOB NOT NULL,
  map_round     INTEGER,
  map_saved_at  TEXT,
  map_bytes     INTEGER,
  map           BLOB,
  CHECK ((map IS NULL) = (map_round IS NULL))
);
)sql";

// Version 8: the frame a decision's pose, target and cell are in (issue 14): "map", or an odom
// robot's own "<robot>/odom" while it was not aligned. Earlier rows are all in map.
constexpr std::string_view kSchemaV8 = R"sql(
ALTER TABLE decisions ADD COLUMN frame TEXT NOT NULL DEFAULT 'map'
  CHECK (frame IN ('map', 'odom'));
)sql";

// Version 9: odom robots in the stored run (issue 14). "robots.frame" says which frame a robot's
// poses and scans are in ("odom": its own "<robot>/odom", a robot without start pose), and
// "alignments" holds every estimate the server made of where such a frame lies in map.
constexpr std::string_view kSchemaV9 = R"sql(
ALTER TABLE robots ADD COLUMN frame TEXT NOT NULL DEFAULT 'map' CHECK (frame IN ('map', 'odom'));
CREATE TABLE alignments (
  id          INTEGER PRIMARY KEY,
  episode_id  INTEGER NOT NULL REFERENCES episodes(id) ON DELETE CASCADE,
  robot_id    INTEGER NOT NULL,
  stamp_s     REAL NOT NULL,
  revision    INTEGER NOT NULL CHECK (revision >= 1),
  aligned     INTEGER NOT NULL CHECK (aligned IN (0, 1)),
  x           REAL NOT NULL,
  y           REAL NOT NULL,
  yaw         REAL NOT NULL,
  score       REAL NOT NULL,
  agreement   REAL NOT NULL,
  UNIQUE (robot_id, revision),
  FOREIGN KEY (robot_id, episode_id) REFERENCES robots(id, episode_id) ON DELETE CASCADE
);
CREATE INDEX alignments_by_episode ON alignments(episode_id, stamp_s);
)sql";

constexpr std::array kMigrations = {
    Migration{1, kSchemaV1}, Migration{2, kSchemaV2}, Migration{3, kSchemaV3},
    Migration{4, kSchemaV4}, Migration{5, kSchemaV5}, Migration{6, kSchemaV6},
    Migration{7, kSchemaV7}, Migration{8, kSchemaV8}, Migration{9, kSchemaV9},
};

// Foreign key enforcement off for the lifetime of this object (it cannot change inside a
// transaction, so it is switched around the migrations' transactions).
class ForeignKeysOff {
 public:
  explicit ForeignKeysOff(Database& db) : db_(db) { db_.Execute("PRAGMA foreign_keys = OFF"); }
  ~ForeignKeysOff() {
    try {
      db_.Execute("PRAGMA foreign_keys = ON");
    } catch (const StorageError&) {
      // Only fails on a broken connection, which the next statement reports.
    }
  }
  ForeignKeysOff(const ForeignKeysOff&) = delete;
  ForeignKeysOff& operator=(const ForeignKeysOff&) = delete;

 private:
  Database& db_;
};

std::string Quoted(const Database& db) { return "'" + db.path().string() + "'"; }

}  // namespace

std::span<const Migration> VorexMigrations() { return kMigrations; }

int LatestSchemaVersion() { return kMigrations.back().version; }

void EnsureSchema(Database& db, std::span<const Migration> migrations) {
  assert(!migrations.empty());
  for (size_t i = 0; i < migrations.size(); ++i) {
    assert(migrations[i].version == static_cast<int>(i) + 1);
  }
  const int latest = migrations.back().version;

  // Reads only: a file that is refused here is left exactly as it was. A file that is not a
  // database at all fails on the first read with SQLITE_NOTADB.
  const int64_t version = db.QueryInt("PRAGMA user_version");
  const int64_t application_id = db.QueryInt("PRAGMA application_id");
  const int64_t objects = db.QueryInt("SELECT count(*) FROM sqlite_schema");
  if (version > latest) {
    throw StorageError("database " + Quoted(db) + " has schema version " + std::to_string(version) +
                       ", newer than version " + std::to_string(latest) +
                       ", the latest this build of vorex knows; it was written by a newer "
                       "vorex. Refusing to open it (the file was not modified).");
  }
  if (version > 0 && application_id != kVorexApplicationId) {
    throw StorageError(Quoted(db) + " is a SQLite database but not a vorex one (application_id " +
                       std::to_string(application_id) + "); refusing to modify it");
  }
  if (version == 0 && objects > 0 && application_id != kVorexApplicationId) {
    throw StorageError(Quoted(db) +
                       " is a SQLite database but not a vorex one (it has tables and no vorex "
                       "schema version); refusing to modify it");
  }
  if (db.read_only()) {
    if (version < latest) {
      throw StorageError("database " + Quoted(db) + " has schema version " +
                         std::to_string(version) + " and needs version " + std::to_string(latest) +
                         "; open it read-write once to upgrade it");
    }
    return;
  }

  const std::optional<std::string> mode = db.QueryText("PRAGMA journal_mode = WAL");
  const bool in_memory = db.path() == ":memory:" || db.path().empty();
  if (mode != "wal" && !(in_memory && mode == "memory")) {
    throw StorageError("cannot switch database " + Quoted(db) + " to WAL mode (journal_mode " +
                       mode.value_or("?") + ")");
  }

  if (version >= latest) return;
  // Migrations may rebuild a table that others reference (DROP TABLE with foreign keys on would
  // cascade); each one's foreign keys are checked before its commit instead.
  assert(!db.InTransaction());
  const ForeignKeysOff foreign_keys_off(db);
  for (const Migration& migration : migrations) {
    if (migration.version <= version) continue;
    Transaction transaction(db);
    // Another process may have migrated while this one waited for the write lock.
    const int64_t current = db.QueryInt("PRAGMA user_version");
    if (current >= migration.version) continue;  // rolls the empty transaction back
    try {
      db.Execute(migration.sql);
    } catch (const StorageError& e) {
      throw StorageError("migration of " + Quoted(db) + " to schema version " +
                             std::to_string(migration.version) + " failed: " + e.what(),
                         e.sqlite_code());
    }
    if (db.Prepare("PRAGMA foreign_key_check").Step()) {
      throw StorageError("migration of " + Quoted(db) + " to schema version " +
                         std::to_string(migration.version) +
                         " failed: it leaves rows whose foreign keys point nowhere");
    }
    // Both header fields are written inside the transaction.
    db.Execute("PRAGMA user_version = " + std::to_string(migration.version));
    if (migration.version == 1) {
      db.Execute("PRAGMA application_id = " + std::to_string(kVorexApplicationId));
    }
    transaction.Commit();
  }
}

}  // namespace vorex
