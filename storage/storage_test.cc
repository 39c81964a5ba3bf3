#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "storage/map_codec.h"
#include "storage/run_store.h"
#include "storage/schema.h"
#include "storage/sha256.h"
#include "storage/sqlite.h"

namespace vorex {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Each test gets its own temporary directory, removed afterwards.
class StorageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "vorex_storage_XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path Path(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// A wall clock that starts at 2025-01-01T00:00:00Z and advances one second per reading.
RunStoreOptions SteppingClock() {
  auto t = std::make_shared<std::chrono::system_clock::time_point>(
      std::chrono::sys_days{std::chrono::year{2025} / 1 / 1});
  RunStoreOptions options;
  options.clock = [t] {
    const auto now = *t;
    *t += std::chrono::seconds(1);
    return now;
  };
  return options;
}

// A run with one running episode and robots 0 and 1.
struct Fixture {
  RunId run;
  EpisodeId episode;
};
Fixture MakeRunningEpisode(RunStore& store, uint64_t seed = 7) {
  const RunId run = store.CreateRun({.strategy = "cost", .world = "office", .config_json = "{}"});
  const EpisodeId episode = store.BeginEpisode(run, 0, seed);
  store.AddRobot(episode, 0, "robot0", RobotSpec{});
  store.AddRobot(episode, 1, "robot1", RobotSpec{});
  return {run, episode};
}

NewDecision DecisionAt(EpisodeId episode, int robot, int step) {
  return {.episode = episode,
          .robot_index = robot,
          .step = step,
          .stamp_s = 0.5 * step,
          .pose = {1.0 + step, -2.0 + 0.25 * robot, 0.1 * step - 3.0},
          .target = Point2{3.0 + step, 4.0 - step},
          .cell = {{0, 0}, {5, 0}, {5, 5}, {0.125, 5}}};
}

// --- SHA-256 -------------------------------------------------------------------------------

std::vector<uint8_t> Bytes(std::string_view s) { return {s.begin(), s.end()}; }

TEST(Sha256Test, MatchesFips180Vectors) {
  EXPECT_EQ(Sha256Hex(Bytes("")),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex(Bytes("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(Bytes("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::vector<uint8_t>(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256Test, PadsCorrectlyAtBlockBoundaries) {
  // Reference digests from Python's hashlib for bytes (7 i + 3) mod 256.
  const std::vector<std::pair<int, std::string>> cases = {
      {55, "e7313d333c272e639f790978283f9eb392e843d0f29b7016828bb1daa4aac70b"},
      {56, "4324d65f3c103567f5589c710bc08f8523f929a9272e3af36fc968e52abc6c27"},
      {63, "81c80242132f230c3bd41b3e63bbcff16107339549214a99614ff26664625055"},
      {64, "39e3d7b6b5d075d37d053ad89b24b41bef4f3c29760c84447cab3f3be1882241"},
      {65, "aacca6ff74fdbb296d165a45cecfa04e5127bc008770fbbdd48006f2d2fae95e"},
      {119, "9ce7368e4daf32341631b492e80359dc9f594b48453cd0dd5bf0b19279cc177e"},
      {120, "7836b787757e95e58b3ca5aec90b1b004e8deba1e50e9675af9cabf1a13a04b5"},
      {1000, "1e9bc38cbf860b9ec31918b065f9b52476c549a782e0e7990bed8ce3868d2371"},
  };
  for (const auto& [n, digest] : cases) {
    std::vector<uint8_t> data(n);
    for (int i = 0; i < n; ++i) data[i] = static_cast<uint8_t>((i * 7 + 3) % 256);
    EXPECT_EQ(Sha256Hex(data), digest) << n << " bytes";
  }
}

// --- The SQLite wrapper --------------------------------------------------------------------

TEST_F(StorageTest, StatementBindsAndReadsEveryType) {
  Database db(Path("t.db"));
  db.Execute("CREATE TABLE t (i INTEGER, d REAL, s TEXT, b BLOB, n INTEGER)");
  const std::vector<uint8_t> blob = {0, 1, 255, 0, 128};
  db.Prepare("INSERT INTO t VALUES (?1, ?2, ?3, ?4, ?5)")
      .BindInt(1, std::numeric_limits<int64_t>::min())
      .BindDouble(2, -0.1)
      .BindText(3, std::string_view("a\0b", 3))
      .BindBlob(4, blob)
      .BindOptionalInt(5, std::nullopt)
      .Run();
  db.Prepare("INSERT INTO t (b) VALUES (?1)").BindBlob(1, {}).Run();
  Statement q = db.Prepare("SELECT i, d, s, b, n FROM t ORDER BY rowid");
  ASSERT_TRUE(q.Step());
  EXPECT_EQ(q.ColumnInt(0), std::numeric_limits<int64_t>::min());
  EXPECT_EQ(q.ColumnDouble(1), -0.1);
  EXPECT_EQ(q.ColumnText(2), std::string("a\0b", 3));
  EXPECT_EQ(q.ColumnBlob(3), blob);
  EXPECT_TRUE(q.IsNull(4));
  EXPECT_EQ(q.ColumnOptionalInt(4), std::nullopt);
  ASSERT_TRUE(q.Step());
  EXPECT_FALSE(q.IsNull(3)) << "an empty span binds an empty blob, not NULL";
  EXPECT_TRUE(q.ColumnBlob(3).empty());
  EXPECT_FALSE(q.Step());
}

TEST_F(StorageTest, ErrorsNameTheFailingSql) {
  Database db(Path("t.db"));
  try {
    db.Execute("CREATE TABLE t (x INTEGER NOT NULL); INSERT INTO t VALUES (NULL)");
    FAIL() << "no exception";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("NOT NULL constraint failed: t.x"));
    EXPECT_THAT(e.what(), HasSubstr("INSERT INTO t VALUES (NULL)"));
    EXPECT_NE(e.sqlite_code(), 0);
  }
  EXPECT_THROW(db.Prepare("SELEKT 1"), StorageError);
}

TEST_F(StorageTest, TransactionRollsBackOnScopeExitAndNestsAsSavepoints) {
  Database db(Path("t.db"));
  db.Execute("CREATE TABLE t (x INTEGER)");
  {
    Transaction outer(db);
    db.Execute("INSERT INTO t VALUES (1)");
  }
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM t"), 0);
  {
    Transaction outer(db);
    db.Execute("INSERT INTO t VALUES (1)");
    {
      Transaction inner(db);
      EXPECT_TRUE(inner.nested());
      db.Execute("INSERT INTO t VALUES (2)");
    }  // rolls back the inner insert only
    {
      Transaction inner(db);
      db.Execute("INSERT INTO t VALUES (3)");
      inner.Commit();
    }
    outer.Commit();
  }
  EXPECT_FALSE(db.InTransaction());
  EXPECT_EQ(db.QueryInt("SELECT group_concat(x) = '1,3' FROM t"), 1);
}

// --- Opening, schema, migrations ------------------------------------------------------------

TEST_F(StorageTest, ASynchronousFullStoreSyncsEveryCommitAndKeepsItsDecisions) {
  {
    RunStore store(Path("full.db"), RunStoreOptions{.synchronous_full = true});
    EXPECT_EQ(store.database().QueryInt("PRAGMA synchronous"), 2);  // FULL
    const Fixture f = MakeRunningEpisode(store);
    store.RecordDecision(DecisionAt(f.episode, 0, 1));
  }
  RunStore again(Path("full.db"));
  EXPECT_EQ(again.database().QueryInt("PRAGMA synchronous"), 1) << "a connection setting only";
  EXPECT_EQ(again.ListDecisions(EpisodeId{1}).size(), 1u);
}

TEST_F(StorageTest, CreatesTheLatestSchemaInWalMode) {
  RunStore store(Path("v.db"));
  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  EXPECT_EQ(db.QueryInt("PRAGMA application_id"), kVorexApplicationId);
  EXPECT_EQ(db.QueryText("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(db.QueryInt("PRAGMA foreign_keys"), 1);
  EXPECT_EQ(db.QueryInt("PRAGMA synchronous"), 1);  // NORMAL
  EXPECT_EQ(db.QueryInt("PRAGMA busy_timeout"), 5000);
  for (const char* table : {"runs", "episodes", "robots", "decisions", "step_metrics",
                            "map_snapshots", "checkpoints"}) {
    Statement q =
        db.Prepare("SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = ?1");
    q.BindText(1, table);
    ASSERT_TRUE(q.Step());
    EXPECT_EQ(q.ColumnInt(0), 1) << table;
  }
  EXPECT_EQ(db.QueryText("PRAGMA integrity_check"), "ok");
}

TEST_F(StorageTest, ReopeningIsIdempotentAndKeepsData) {
  int64_t objects = 0;
  RunId run;
  {
    RunStore store(Path("v.db"));
    run = store.CreateRun({.strategy = "cost", .world = "hall"});
    objects = store.database().QueryInt("SELECT count(*) FROM sqlite_schema");
  }
  for (int i = 0; i < 2; ++i) {
    RunStore store(Path("v.db"));
    EXPECT_EQ(store.database().QueryInt("PRAGMA user_version"), LatestSchemaVersion());
    EXPECT_EQ(store.database().QueryInt("SELECT count(*) FROM sqlite_schema"), objects);
    ASSERT_EQ(store.ListRuns().size(), 1u);
    EXPECT_EQ(store.ListRuns()[0].id, run);
  }
}

TEST_F(StorageTest, RefusesANewerSchemaVersionWithoutModifyingTheFile) {
  const fs::path path = Path("new.db");
  {
    RunStore store(path);
    store.CreateRun({.strategy = "cost", .world = "hall"});
    store.database().Execute("PRAGMA user_version = " + std::to_string(LatestSchemaVersion() + 1));
  }
  const std::string before = ReadBytes(path);
  try {
    RunStore store(path);
    FAIL() << "opened a database from the future";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string()));
    EXPECT_THAT(e.what(), HasSubstr("newer"));
  }
  EXPECT_THROW(RunStore(path, {.read_only = true}), StorageError);
  EXPECT_EQ(ReadBytes(path), before);
}

TEST_F(StorageTest, RefusesAFileThatIsNotADatabaseWithoutModifyingIt) {
  const fs::path path = Path("notes.txt");
  std::string garbage = "these are my notes, not a database\n";
  for (int i = 0; i < 200; ++i) garbage += static_cast<char>(i * 37);
  WriteBytes(path, garbage);
  try {
    RunStore store(path);
    FAIL() << "opened a text file";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string()));
    EXPECT_THAT(e.what(), HasSubstr("not a SQLite database"));
  }
  EXPECT_EQ(ReadBytes(path), garbage);
  EXPECT_FALSE(fs::exists(path.string() + "-wal"));
  EXPECT_FALSE(fs::exists(path.string() + "-journal"));
}

TEST_F(StorageTest, RefusesACorruptFileWithASqliteHeaderWithoutModifyingIt) {
  const fs::path path = Path("corrupt.db");
  std::string bytes("SQLite format 3\0", 16);
  std::mt19937 random(3);
  for (int i = 0; i < 8192; ++i) bytes += static_cast<char>(random());
  WriteBytes(path, bytes);
  try {
    RunStore store(path);
    FAIL() << "opened a corrupt file";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string()));
  }
  EXPECT_EQ(ReadBytes(path), bytes);
}

TEST_F(StorageTest, RefusesAnotherApplicationsSqliteDatabase) {
  const fs::path path = Path("other.db");
  {
    Database db(path);
    db.Execute("CREATE TABLE contacts (name TEXT); INSERT INTO contacts VALUES ('ada')");
  }
  const std::string before = ReadBytes(path);
  try {
    RunStore store(path);
    FAIL() << "took over another application's database";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a vorex one"));
  }
  EXPECT_EQ(ReadBytes(path), before);
}

TEST_F(StorageTest, RefusesADirectory) { EXPECT_THROW(RunStore store(dir_), StorageError); }

TEST_F(StorageTest, EachMigrationIsOneTransaction) {
  const fs::path path = Path("m.db");
  const std::vector<Migration> broken = {
      {1, "CREATE TABLE a (x INTEGER);"},
      {2, "CREATE TABLE b (x INTEGER);"},
      {3, "CREATE TABLE c (x INTEGER); INSERT INTO nowhere VALUES (1);"},
  };
  {
    Database db(path);
    try {
      EnsureSchema(db, broken);
      FAIL() << "a broken migration succeeded";
    } catch (const StorageError& e) {
      EXPECT_THAT(e.what(), HasSubstr("schema version 3"));
    }
    EXPECT_EQ(db.QueryInt("PRAGMA user_version"), 2);
    EXPECT_EQ(db.QueryInt("SELECT count(*) FROM sqlite_schema WHERE name = 'c'"), 0);
  }
  std::vector<Migration> fixed = broken;
  fixed[2].sql = "CREATE TABLE c (x INTEGER);";
  Database db(path);
  EnsureSchema(db, fixed);
  EnsureSchema(db, fixed);
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), 3);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM sqlite_schema WHERE name IN ('a', 'b', 'c')"), 3);
}

TEST_F(StorageTest, ConnectionsOpeningANewFileAtOnceMigrateItOnce) {
  const fs::path path = Path("race.db");
  std::vector<std::thread> threads;
  std::atomic<int> failures = 0;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      try {
        RunStore store(path);
        store.CreateRun({.strategy = "cost", .world = "hall"});
      } catch (const StorageError& e) {
        ++failures;
        ADD_FAILURE() << e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures, 0);
  RunStore store(path);
  EXPECT_EQ(store.ListRuns().size(), 4u);
}

TEST_F(StorageTest, ReadOnlyNeverCreatesOrWrites) {
  const fs::path path = Path("ro.db");
  EXPECT_THROW(RunStore(path, {.read_only = true}), StorageError);
  EXPECT_FALSE(fs::exists(path));
  { RunStore(path).CreateRun({.strategy = "cost", .world = "hall"}); }
  RunStore reader(path, {.read_only = true});
  EXPECT_EQ(reader.ListRuns().size(), 1u);
  EXPECT_THROW(reader.CreateRun({.strategy = "cost", .world = "hall"}), StorageError);
}

// --- One writing process: the owner lock -------------------------------------------------

// Runs "body" in a forked child process and returns its exit code (what "body" returns; 100 if
// it threw something unexpected).
int InChild(const std::function<int()>& body) {
  const pid_t child = fork();
  if (child == 0) {
    int code = 100;
    try {
      code = body();
    } catch (...) {
    }
    _exit(code);
  }
  int status = 0;
  waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST_F(StorageTest, ASecondProcessIsRefusedBeforeItTouchesARowAndReadersStillWork) {
  const fs::path path = Path("v.db");
  RunStore owner(path);
  const Fixture f = MakeRunningEpisode(owner);
  owner.RecordDecision(DecisionAt(f.episode, 0, 1));
  const pid_t owner_pid = getpid();

  // What a second vorexd does on start: open for writing, then close what "a previous process
  // left running".
  EXPECT_EQ(InChild([&] {
              try {
                RunStore second(path);
                second.MarkInterrupted();
                return 1;
              } catch (const StorageError& e) {
                const std::string what = e.what();
                if (what.find(path.string()) == std::string::npos) return 2;
                if (what.find("process " + std::to_string(owner_pid)) == std::string::npos) {
                  return 3;
                }
              }
              if (OwnerLock::OwnerOf(path) != owner_pid) return 4;
              // `vorex runs list` meanwhile.
              RunStore reader(path, {.read_only = true});
              if (reader.ListRuns().size() != 1) return 5;
              if (reader.ListDecisions(f.episode).size() != 1) return 6;
              return 0;
            }),
            0);
  EXPECT_EQ(owner.GetRun(f.run)->run.status, RunStatus::kRunning);
  EXPECT_EQ(owner.GetEpisode(f.episode)->status, EpisodeStatus::kRunning);
  owner.RecordDecision(DecisionAt(f.episode, 1, 2));  // the owner goes on recording
  EXPECT_EQ(owner.ListDecisions(f.episode).size(), 2u);
  EXPECT_EQ(ReadBytes(OwnerLock::LockFileOf(path)), std::to_string(owner_pid) + "\n");
}

TEST_F(StorageTest, TheOwnerLockGoesWithItsLastRunStoreOfTheProcess) {
  const fs::path path = Path("v.db");
  const auto child_can_write = [&] {
    return InChild([&] {
      RunStore store(path);
      store.CreateRun({.strategy = "cost", .world = "hall"});
      return 0;
    });
  };
  {
    RunStore first(path);
    {
      // Several RunStores of one process share the lock (and may all write).
      RunStore second(path);
      second.CreateRun({.strategy = "cost", .world = "hall"});
      first.CreateRun({.strategy = "cost", .world = "hall"});
    }
    // Closing "second" did not release the lock "first" still needs.
    EXPECT_NE(child_can_write(), 0);
    EXPECT_EQ(OwnerLock::OwnerOf(path), getpid());
  }
  EXPECT_EQ(OwnerLock::OwnerOf(path), std::nullopt);
  EXPECT_EQ(child_can_write(), 0);
  // A read-only store takes no lock: a writer may come while it is open.
  RunStore reader(path, {.read_only = true});
  EXPECT_EQ(child_can_write(), 0);
  EXPECT_EQ(reader.ListRuns().size(), 4u);
}

TEST_F(StorageTest, ASymbolicLinkToAnOwnedDatabaseIsRefusedToo) {
  const fs::path path = Path("v.db");
  RunStore owner(path);
  fs::create_symlink(path, Path("link.db"));
  EXPECT_EQ(OwnerLock::LockFileOf(Path("link.db")), OwnerLock::LockFileOf(path));
  EXPECT_EQ(InChild([&] {
              try {
                RunStore second(Path("link.db"));
                return 1;
              } catch (const StorageError& e) {
                return std::string(e.what()).find("in use by process") != std::string::npos ? 0 : 2;
              }
            }),
            0);
}

TEST_F(StorageTest, AKilledOwnerLeavesNoStaleLock) {
  const fs::path path = Path("v.db");
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(ready[0]);
    try {
      RunStore store(path);
      store.CreateRun({.strategy = "cost", .world = "hall"});
      const char byte = 1;
      if (write(ready[1], &byte, 1) != 1) _exit(3);
      pause();
    } catch (...) {
    }
    _exit(2);
  }
  close(ready[1]);
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1) << "the child could not open the database";
  close(ready[0]);
  try {
    RunStore store(path);
    FAIL() << "opened a database another process owns";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("in use by process " + std::to_string(child)));
    EXPECT_THAT(e.what(), HasSubstr(path.string()));
  }
  EXPECT_EQ(OwnerLock::OwnerOf(path), child);
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  RunStore store(path);
  EXPECT_EQ(store.MarkInterrupted().runs, 1);
}

// --- A corrupt file is refused before anything is written -----------------------------------

TEST_F(StorageTest, RefusesACorruptFileBeforeWritingToIt) {
  const fs::path path = Path("v.db");
  {
    RunStore store(path);
    const Fixture f = MakeRunningEpisode(store);
    for (int step = 0; step < 2000; ++step)
      store.RecordDecision(DecisionAt(f.episode, step % 2, step));
    store.CheckpointWal();
  }
  // Overwrite the last three pages (decision rows and index entries) with noise.
  std::string bytes = ReadBytes(path);
  const size_t page = 4096;
  ASSERT_GT(bytes.size(), 20 * page);
  std::mt19937 random(8);
  for (size_t i = bytes.size() - 3 * page; i < bytes.size(); ++i) {
    bytes[i] = static_cast<char>(random());
  }
  WriteBytes(path, bytes);

  try {
    RunStore store(path);
    FAIL() << "opened a corrupt database for writing";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string()));
    EXPECT_THAT(e.what(), HasSubstr("corrupt"));
    EXPECT_THAT(e.what(), HasSubstr("nothing was written"));
  }
  EXPECT_EQ(ReadBytes(path), bytes);
  EXPECT_TRUE(!fs::exists(path.string() + "-wal") || fs::file_size(path.string() + "-wal") == 0);
  // The check is what refuses it: its header and schema still read fine.
  EXPECT_NO_THROW(RunStore(path, {.quick_check = false}));
}

// --- Migrations from older schema versions ---------------------------------------------------

TEST_F(StorageTest, MigratesASchema1DatabaseWithItsData) {
  const fs::path path = Path("v1.db");
  std::vector<uint8_t> raw_cells(6 * 4);
  for (size_t i = 0; i < raw_cells.size(); ++i)
    raw_cells[i] = i % 3 == 0 ? 0xff : i % 3 == 1 ? 0 : 100;
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(1));
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 1);
    db.Execute(R"sql(
INSERT INTO runs VALUES (1, '2025-01-01T00:00:00.000Z', '2025-01-01T01:00:00.000Z', 'cost',
                         'office', '{"robots":2}', 'lab', 'finished');
INSERT INTO runs VALUES (2, '2025-01-02T00:00:00.000Z', NULL, 'rrt', 'live', '{}', 'lab',
                         'running');
INSERT INTO episodes VALUES (1, 1, 0, -3, '2025-01-01T00:00:01.000Z',
                             '2025-01-01T00:10:00.000Z', 'success', 40, 321.5, 0.91, 0.12,
                             77.25, 0.9);
INSERT INTO episodes VALUES (2, 1, 1, 8, '2025-01-01T00:11:00.000Z',
                             '2025-01-01T00:12:00.000Z', 'no_frontier', 3, 10, 0.2, 0, 1, NULL);
INSERT INTO episodes (id, run_id, episode_index, seed, started_at)
  VALUES (3, 2, 0, 5, '2025-01-02T00:00:01.000Z');
INSERT INTO robots VALUES (1, 1, 0, 'robot0', '{"radius":0.2}');
INSERT INTO robots VALUES (2, 1, 1, 'robot1', '{}');
INSERT INTO robots VALUES (3, 3, 0, 'robot0', '{}');
INSERT INTO decisions VALUES (1, 1, 1, 1, 0.5, 1, 2, 0.25, 3, 4, '[[0,0],[1,0],[1,1]]',
                              'reached', 2.5, '2025-01-01T00:00:02.000Z');
INSERT INTO decisions VALUES (2, 1, 2, 1, 0.5, 5, 6, -1, NULL, NULL, NULL, NULL, NULL,
                              '2025-01-01T00:00:02.500Z');
INSERT INTO decisions VALUES (3, 3, 3, 1, 0.5, 0, 0, 0, 1, 1, NULL, NULL, NULL,
                              '2025-01-02T00:00:02.000Z');
INSERT INTO step_metrics VALUES (1, 1, 0.5, 0.1, 12.5, 0.09, '2025-01-01T00:00:02.000Z');
INSERT INTO checkpoints VALUES (1, 'office', 'vrmatd3', 100, 1, '2025-01-01T01:00:00.000Z',
  '{}', 3, 'ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad', x'616263');
)sql");
    Statement snapshot = db.Prepare(
        "INSERT INTO map_snapshots VALUES (1, 1, 40, 0.05, -1.5, 2.25, 6, 4, "
        "'2025-01-01T00:10:00.000Z', ?1)");
    snapshot.BindBlob(1, raw_cells);
    snapshot.Run();
  }

  RunStore store(path);
  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  EXPECT_EQ(db.QueryText("PRAGMA integrity_check"), "ok");
  EXPECT_FALSE(db.Prepare("PRAGMA foreign_key_check").Step());
  EXPECT_EQ(db.QueryInt("PRAGMA foreign_keys"), 1) << "switched back on after the migration";
  // The tables that point at the rebuilt episodes still do.
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM sqlite_schema WHERE sql LIKE '%episodes_v2%' "
                        "OR sql LIKE '%map_snapshots_v2%'"),
            0);

  const std::vector<StoredRun> runs = store.ListRuns();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].status, RunStatus::kFinished);
  EXPECT_EQ(runs[0].episode_count, 2);
  EXPECT_EQ(runs[0].config_json, R"({"robots":2})");
  const auto details = store.GetRun(RunId{1});
  ASSERT_EQ(details->episodes.size(), 2u);
  const StoredEpisode& e = details->episodes[0];
  EXPECT_EQ(e.status, EpisodeStatus::kSuccess);
  EXPECT_EQ(e.seed, std::numeric_limits<uint64_t>::max() - 2);
  EXPECT_EQ(e.steps, 40);
  EXPECT_EQ(e.time_s, 321.5);
  EXPECT_EQ(e.path_m, 77.25);
  EXPECT_EQ(details->episodes[1].status, EpisodeStatus::kNoFrontier);
  EXPECT_EQ(details->episodes[1].true_coverage, std::nullopt);
  const std::vector<StoredDecision> decisions = store.ListDecisions(EpisodeId{1});
  ASSERT_EQ(decisions.size(), 2u);
  EXPECT_EQ(decisions[0].outcome, GoalStatus::kReached);
  EXPECT_EQ(decisions[0].cell.size(), 3u);
  EXPECT_EQ(decisions[1].robot_name, "robot1");
  EXPECT_EQ(decisions[1].target, std::nullopt);
  EXPECT_EQ(store.ListRobots(EpisodeId{1})[0].spec.radius, 0.2);
  EXPECT_EQ(store.ListStepMetrics(EpisodeId{1}).at(0).explored_m2, 12.5);
  EXPECT_EQ(store.LoadCheckpoint(CheckpointId{1})->bytes, Bytes("abc"));

  // The uncompressed snapshot of schema 1 reads as it was written.
  const auto old = store.LoadMapSnapshot(EpisodeId{1});
  ASSERT_TRUE(old);
  EXPECT_EQ(old->step, 40);
  EXPECT_EQ(old->grid.geometry(), GridGeometry(0.05, {-1.5, 2.25}, {6, 4}));
  EXPECT_EQ(std::vector<uint8_t>(old->grid.data().begin(), old->grid.data().end()), raw_cells);
  EXPECT_EQ(db.QueryText("SELECT encoding FROM map_snapshots"), "raw");
  // ... and counts as "unchanged" against the same map; a changed one is stored compressed.
  EXPECT_FALSE(store.SaveMapSnapshot(EpisodeId{1}, 41, old->grid));
  std::vector<int8_t> changed = old->grid.data();
  changed[0] = 0;
  EXPECT_TRUE(
      store.SaveMapSnapshot(EpisodeId{1}, 42, OccupancyGrid(old->grid.geometry(), changed)));
  EXPECT_EQ(db.QueryText("SELECT encoding FROM map_snapshots WHERE step = 42"), "zlib");

  // The running episode of the old file ends "stalled", a status schema 1 did not allow.
  store.EndEpisode(EpisodeId{3}, {.status = EpisodeStatus::kStalled, .steps = 1});
  EXPECT_EQ(store.GetEpisode(EpisodeId{3})->status, EpisodeStatus::kStalled);
  // Foreign keys into the rebuilt tables hold and cascade.
  EXPECT_THROW(store.RecordDecision(DecisionAt(EpisodeId{99}, 0, 1)), StorageError);
  db.Execute("DELETE FROM runs WHERE id = 1");
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM episodes"), 1);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM robots"), 1);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM decisions"), 1);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM step_metrics"), 0);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM map_snapshots"), 0);
  EXPECT_EQ(store.LoadCheckpoint(CheckpointId{1})->info.run, std::nullopt);
}

TEST_F(StorageTest, AReaderNeedsTheMigrationDoneFirst) {
  const fs::path path = Path("v1.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(1));
  }
  try {
    RunStore reader(path, {.read_only = true});
    FAIL() << "read a schema 1 file as if it were the latest";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("open it read-write once"));
  }
  { RunStore store(path); }
  RunStore reader(path, {.read_only = true});
  EXPECT_TRUE(reader.ListRuns().empty());
}

TEST_F(StorageTest, MigratesASchema2DatabaseAndRecordsPosesInIt) {
  const fs::path path = Path("v2.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(2));
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 2);
    db.Execute(R"sql(
INSERT INTO runs VALUES (1, '2025-01-01T00:00:00.000Z', NULL, 'cost', 'office', '{}', 'lab',
                         'running');
INSERT INTO episodes (id, run_id, episode_index, seed, started_at, status)
  VALUES (1, 1, 0, 5, '2025-01-01T00:00:01.000Z', 'stalled');
INSERT INTO episodes (id, run_id, episode_index, seed, started_at)
  VALUES (2, 1, 1, 6, '2025-01-01T00:00:02.000Z');
INSERT INTO robots VALUES (1, 2, 0, 'robot0', '{}');
)sql");
  }
  RunStore store(path);
  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  EXPECT_EQ(db.QueryText("PRAGMA integrity_check"), "ok");
  EXPECT_FALSE(db.Prepare("PRAGMA foreign_key_check").Step());
  // Old episodes have no strategy of their own: they read the run's.
  const StoredEpisode old = *store.GetEpisode(EpisodeId{1});
  EXPECT_EQ(old.status, EpisodeStatus::kStalled);
  EXPECT_EQ(old.strategy, "cost");
  EXPECT_EQ(old.world, "office");
  const NewPose pose{.robot_index = 0, .stamp_s = 1.5, .pose = {1, 2, 0.5}};
  store.RecordPoses(EpisodeId{2}, std::span(&pose, 1));
  ASSERT_EQ(store.ListPoses(EpisodeId{2}).size(), 1u);
  EXPECT_EQ(store.ListPoses(EpisodeId{2})[0].robot, StoredRobotId{1});
  EXPECT_TRUE(store.ListScans(EpisodeId{2}).empty());
}

TEST_F(StorageTest, MigratesASchema3DatabaseAndItsDecisionsToVersion4) {
  const fs::path path = Path("v3.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(3));
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 3);
    db.Execute(R"sql(
INSERT INTO runs VALUES (1, '2025-01-01T00:00:00.000Z', NULL, 'cost', 'office', '{}', 'lab',
                         'running');
INSERT INTO episodes (id, run_id, episode_index, seed, started_at)
  VALUES (1, 1, 0, 5, '2025-01-01T00:00:01.000Z');
INSERT INTO robots VALUES (1, 1, 0, 'robot0', '{}');
INSERT INTO decisions (id, episode_id, robot_id, step, stamp_s, pose_x, pose_y, pose_yaw,
                       target_x, target_y, cell, decided_at)
  VALUES (1, 1, 1, 1, 0.5, 0, 0, 0, 2, 3, '[[0,0],[1,0],[1,1]]', '2025-01-01T00:00:02.000Z'),
         (2, 1, 1, 2, 1.5, 2, 3, 0, NULL, NULL, '[[0,0],[1,0],[1,1]]',
          '2025-01-01T00:00:03.000Z'),
         (3, 1, 1, 3, 2.5, 2, 3, 0, NULL, NULL, NULL, '2025-01-01T00:00:04.000Z');
)sql");
  }
  RunStore store(path);
  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  EXPECT_EQ(db.QueryText("PRAGMA integrity_check"), "ok");
  EXPECT_FALSE(db.Prepare("PRAGMA foreign_key_check").Step());
  // What the old rows were: vorexd's Euclidean cells, and no target for want of a frontier.
  const std::vector<StoredDecision> old = store.ListDecisions(EpisodeId{1});
  ASSERT_EQ(old.size(), 3u);
  EXPECT_EQ(old[0].cell_kind, CellKind::kEuclidean);
  EXPECT_EQ(old[0].cell.size(), 3u);
  EXPECT_EQ(old[0].no_target, NoTargetReason::kNone);
  EXPECT_EQ(old[1].cell_kind, CellKind::kEuclidean);
  EXPECT_EQ(old[1].no_target, NoTargetReason::kNoFrontier);
  EXPECT_EQ(old[2].cell_kind, CellKind::kNone);
  EXPECT_EQ(old[2].no_target, NoTargetReason::kNoFrontier);
  for (const StoredDecision& d : old) EXPECT_FALSE(d.out_of_time);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM decisions WHERE no_target_reason IS NULL"), 1);
  // The new columns take the new record, and nothing else.
  NewDecision record = DecisionAt(EpisodeId{1}, 0, 4);
  record.target.reset();
  record.cell.clear();
  record.no_target = NoTargetReason::kOutOfTime;
  record.out_of_time = true;
  store.RecordDecision(record);
  EXPECT_EQ(store.ListDecisions(EpisodeId{1}).back().no_target, NoTargetReason::kOutOfTime);
  EXPECT_THROW(db.Execute("UPDATE decisions SET no_target_reason = 'bored' WHERE id = 2"),
               StorageError);
  EXPECT_THROW(db.Execute("UPDATE decisions SET cell_kind = 'square' WHERE id = 2"), StorageError);
}

TEST_F(StorageTest, MigratesASchema1DatabaseToTheLatestVersion) {
  const fs::path path = Path("v1.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(1));
  }
  RunStore store(path);
  EXPECT_EQ(store.database().QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  const Fixture f = MakeRunningEpisode(store);
  const NewPose pose{.robot_index = 1, .stamp_s = 0.0, .pose = {0, 0, 0}};
  store.RecordPoses(f.episode, std::span(&pose, 1));
  EXPECT_EQ(store.ListPoses(f.episode).size(), 1u);
}

// --- The typed API -------------------------------------------------------------------------

TEST_F(StorageTest, RunRoundTrip) {
  RunStore store(Path("v.db"), SteppingClock());
  const RunId run = store.CreateRun({.strategy = "vrmatd3",
                                     .world = "maps/office.yaml",
                                     .config_json = R"({"robots":2,"seed":1})",
                                     .host = "lab-pc"});
  const auto details = store.GetRun(run);
  ASSERT_TRUE(details);
  EXPECT_EQ(details->run.started_at, "2025-01-01T00:00:00.000Z");
  EXPECT_EQ(details->run.ended_at, std::nullopt);
  EXPECT_EQ(details->run.strategy, "vrmatd3");
  EXPECT_EQ(details->run.world, "maps/office.yaml");
  EXPECT_EQ(details->run.config_json, R"({"robots":2,"seed":1})");
  EXPECT_EQ(details->run.host, "lab-pc");
  EXPECT_EQ(details->run.status, RunStatus::kRunning);
  EXPECT_TRUE(details->episodes.empty());

  store.FinishRun(run);
  const StoredRun finished = store.GetRun(run)->run;
  EXPECT_EQ(finished.status, RunStatus::kFinished);
  EXPECT_EQ(finished.ended_at, "2025-01-01T00:00:01.000Z");
  EXPECT_THROW(store.FinishRun(run), StorageError);
  EXPECT_EQ(store.GetRun(RunId{run.value + 100}), std::nullopt);
  EXPECT_FALSE(store.ListRuns()[0].host.empty());
}

TEST_F(StorageTest, PosesListByRobotThenStampAndReplaceASampleOfTheSameStamp) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const std::vector<NewPose> poses = {
      {.robot_index = 1, .stamp_s = 0.4, .pose = {1.0, 2.0, 0.5}},
      {.robot_index = 0, .stamp_s = 0.2, .pose = {-1.0, 0.25, -3.0}},
      {.robot_index = 1, .stamp_s = 0.2, .pose = {0.5, 2.0, 0.25}},
      {.robot_index = 0, .stamp_s = 0.0, .pose = {-1.5, 0.0, 3.0}},
  };
  store.RecordPoses(f.episode, poses);
  const NewPose again{.robot_index = 1, .stamp_s = 0.4, .pose = {9.0, 9.0, 1.0}};
  store.RecordPoses(f.episode, std::span(&again, 1));
  const std::vector<StoredRobot> robots = store.ListRobots(f.episode);
  const std::vector<StoredPose> stored = store.ListPoses(f.episode);
  ASSERT_EQ(stored.size(), 4u);
  EXPECT_EQ(stored[0].robot, robots[0].id);
  EXPECT_EQ(stored[0].stamp_s, 0.0);
  EXPECT_EQ(stored[0].pose, (Pose2{-1.5, 0.0, 3.0}));
  EXPECT_EQ(stored[1].stamp_s, 0.2);
  EXPECT_EQ(stored[2].robot, robots[1].id);
  EXPECT_EQ(stored[2].pose, (Pose2{0.5, 2.0, 0.25}));
  EXPECT_EQ(stored[3].pose, (Pose2{9.0, 9.0, 1.0}));
  EXPECT_TRUE(store.ListPoses(EpisodeId{f.episode.value + 1}).empty());
}

TEST_F(StorageTest, RecordPosesStoresNothingOfABatchWithABadSample) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const std::vector<NewPose> unregistered = {
      {.robot_index = 0, .stamp_s = 0.0, .pose = {}},
      {.robot_index = 7, .stamp_s = 0.0, .pose = {}},
  };
  try {
    store.RecordPoses(f.episode, unregistered);
    FAIL() << "stored a pose of an unregistered robot";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("robot 7 is not registered"));
  }
  const std::vector<NewPose> not_finite = {
      {.robot_index = 0, .stamp_s = 0.0, .pose = {}},
      {.robot_index = 1, .stamp_s = 1.0, .pose = {0, std::nan(""), 0}},
  };
  EXPECT_THROW(store.RecordPoses(f.episode, not_finite), StorageError);
  const NewPose one{.robot_index = 0, .stamp_s = 0.0, .pose = {}};
  try {
    store.RecordPoses(EpisodeId{99}, std::span(&one, 1));
    FAIL() << "stored a pose in an unknown episode";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no episode 99"));
  }
  EXPECT_TRUE(store.ListPoses(f.episode).empty());
}

TEST_F(StorageTest, ScansRoundTripToTheMillimetre) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const float inf = std::numeric_limits<float>::infinity();
  NewScan scan{.robot_index = 1, .stamp_s = 2.5, .pose = {1.0, -2.0, 0.75}};
  scan.scan.angle_min = -3.14159;
  scan.scan.angle_increment = 0.0087;
  scan.scan.range_min = 0.12;
  scan.scan.range_max = 5.0;
  scan.scan.ranges = {0.0f, 1.2344f, 4.9996f, 5.0f, 65.533f, 70.0f, inf, std::nanf(""), -1.0f};
  store.RecordScan(f.episode, scan);
  NewScan earlier = scan;
  earlier.robot_index = 0;
  earlier.stamp_s = 9.0;
  earlier.scan.ranges = {};
  store.RecordScans(f.episode, std::span(&earlier, 1));

  const std::vector<StoredScan> scans = store.ListScans(f.episode);
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0].robot, store.ListRobots(f.episode)[0].id);
  EXPECT_TRUE(scans[0].scan.ranges.empty());
  const StoredScan& s = scans[1];
  EXPECT_EQ(s.stamp_s, 2.5);
  EXPECT_EQ(s.pose, (Pose2{1.0, -2.0, 0.75}));
  EXPECT_EQ(s.scan.angle_min, -3.14159);
  EXPECT_EQ(s.scan.angle_increment, 0.0087);
  EXPECT_EQ(s.scan.range_min, 0.12);
  EXPECT_EQ(s.scan.range_max, 5.0);
  ASSERT_EQ(s.scan.ranges.size(), 9u);
  EXPECT_EQ(s.scan.ranges[0], 0.0f);
  EXPECT_NEAR(s.scan.ranges[1], 1.234f, 1e-6);
  EXPECT_NEAR(s.scan.ranges[2], 5.0f, 1e-6);
  EXPECT_NEAR(s.scan.ranges[3], 5.0f, 1e-6);
  EXPECT_NEAR(s.scan.ranges[4], 65.533f, 1e-4);
  EXPECT_EQ(s.scan.ranges[5], inf);
  EXPECT_EQ(s.scan.ranges[6], inf);
  EXPECT_TRUE(std::isnan(s.scan.ranges[7]));
  EXPECT_TRUE(std::isnan(s.scan.ranges[8]));
  EXPECT_EQ(store.database().QueryInt("SELECT length(ranges) FROM scans WHERE beams = 9"), 18);

  NewScan bad = scan;
  bad.scan.range_max = std::numeric_limits<double>::infinity();
  EXPECT_THROW(store.RecordScan(f.episode, bad), StorageError);
  bad = scan;
  bad.robot_index = 5;
  EXPECT_THROW(store.RecordScan(f.episode, bad), StorageError);
  EXPECT_EQ(store.ListScans(f.episode).size(), 2u);
}

TEST_F(StorageTest, ListMapSnapshotStepsNamesEveryStoredSnapshotInOrder) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const GridGeometry geometry(0.5, {0, 0}, {2, 2});
  EXPECT_TRUE(store.SaveMapSnapshot(f.episode, 7, OccupancyGrid(geometry, {0, 0, 0, 0})));
  EXPECT_TRUE(store.SaveMapSnapshot(f.episode, 3, OccupancyGrid(geometry, {-1, 0, 0, 0})));
  EXPECT_FALSE(store.SaveMapSnapshot(f.episode, 9, OccupancyGrid(geometry, {0, 0, 0, 0})));
  EXPECT_EQ(store.ListMapSnapshotSteps(f.episode), (std::vector<int>{3, 7}));
  EXPECT_TRUE(store.ListMapSnapshotSteps(EpisodeId{99}).empty());
}

TEST_F(StorageTest, DeletingARunDeletesItsPosesAndScans) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const NewPose pose{.robot_index = 0, .stamp_s = 0.0, .pose = {}};
  store.RecordPoses(f.episode, std::span(&pose, 1));
  NewScan scan{.robot_index = 1, .stamp_s = 0.0, .pose = {}};
  scan.scan.ranges = {1.0f};
  store.RecordScan(f.episode, scan);
  store.FinishRun(f.run);
  EXPECT_EQ(store.Prune({.keep_runs = 0}).runs.size(), 1u);
  EXPECT_EQ(store.database().QueryInt("SELECT count(*) FROM poses"), 0);
  EXPECT_EQ(store.database().QueryInt("SELECT count(*) FROM scans"), 0);
}

TEST_F(StorageTest, AnEpisodeMayNameItsOwnStrategyAndWorld) {
  RunStore store(Path("v.db"));
  const RunId run = store.CreateRun({.strategy = "cost,utility", .world = "hall"});
  const EpisodeId own = store.BeginEpisode(run, 0, 1, "utility", "office");
  const EpisodeId inherited = store.BeginEpisode(run, 1, 1);
  EXPECT_EQ(store.GetEpisode(own)->strategy, "utility");
  EXPECT_EQ(store.GetEpisode(own)->world, "office");
  EXPECT_EQ(store.GetRun(run)->episodes[1].id, inherited);
  EXPECT_EQ(store.GetRun(run)->episodes[1].strategy, "cost,utility");
  EXPECT_EQ(store.GetRun(run)->episodes[1].world, "hall");
}

TEST_F(StorageTest, CreateRunFillsInTheHostAndRejectsInvalidJson) {
  RunStore store(Path("v.db"));
  const RunId run = store.CreateRun({.strategy = "cost", .world = "hall"});
  EXPECT_FALSE(store.GetRun(run)->run.host.empty());
  EXPECT_THROW(store.CreateRun({.strategy = "cost", .world = "hall", .config_json = "{oops"}),
               StorageError);
  EXPECT_EQ(store.ListRuns().size(), 1u);
}

TEST_F(StorageTest, EpisodeRoundTrip) {
  RunStore store(Path("v.db"));
  const RunId run = store.CreateRun({.strategy = "cost", .world = "hall"});
  const uint64_t big_seed = std::numeric_limits<uint64_t>::max() - 5;
  const EpisodeId second = store.BeginEpisode(run, 1, big_seed);
  const EpisodeId first = store.BeginEpisode(run, 0, 42);
  EXPECT_THROW(store.BeginEpisode(run, 0, 1), StorageError) << "index is unique in a run";

  store.EndEpisode(first, {.status = EpisodeStatus::kStepCap,
                           .steps = 20,
                           .time_s = 123.5,
                           .coverage = 0.75,
                           .overlap = 0.125,
                           .path_m = 88.25,
                           .true_coverage = 0.7});
  EXPECT_THROW(store.EndEpisode(first, {}), StorageError) << "already ended";
  EXPECT_THROW(store.EndEpisode(second, {.status = EpisodeStatus::kRunning}), StorageError);

  const auto details = store.GetRun(run);
  ASSERT_TRUE(details);
  EXPECT_EQ(details->run.episode_count, 2);
  ASSERT_EQ(details->episodes.size(), 2u);
  const StoredEpisode& e0 = details->episodes[0];
  EXPECT_EQ(e0.id, first);
  EXPECT_EQ(e0.index, 0);
  EXPECT_EQ(e0.seed, 42u);
  EXPECT_EQ(e0.status, EpisodeStatus::kStepCap);
  EXPECT_TRUE(e0.ended_at);
  EXPECT_EQ(e0.steps, 20);
  EXPECT_EQ(e0.time_s, 123.5);
  EXPECT_EQ(e0.coverage, 0.75);
  EXPECT_EQ(e0.overlap, 0.125);
  EXPECT_EQ(e0.path_m, 88.25);
  EXPECT_EQ(e0.true_coverage, 0.7);
  const StoredEpisode& e1 = details->episodes[1];
  EXPECT_EQ(e1.seed, big_seed);
  EXPECT_EQ(e1.status, EpisodeStatus::kRunning);
  EXPECT_EQ(e1.steps, std::nullopt);
  EXPECT_EQ(e1.ended_at, std::nullopt);
}

TEST_F(StorageTest, AnEpisodeCanEndStalled) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  store.EndEpisode(f.episode, {.status = EpisodeStatus::kStalled, .steps = 12, .coverage = 0.4});
  EXPECT_EQ(store.GetEpisode(f.episode)->status, EpisodeStatus::kStalled);
  EXPECT_EQ(store.database().QueryText("SELECT status FROM episodes"), "stalled");
  EXPECT_EQ(ToString(EpisodeStatus::kStalled), "stalled");
  EXPECT_EQ(ParseEpisodeStatus("stalled"), EpisodeStatus::kStalled);
  EXPECT_EQ(ParseEpisodeStatus("no_frontier"), EpisodeStatus::kNoFrontier);
  EXPECT_EQ(ParseEpisodeStatus("stuck"), std::nullopt);
}

TEST_F(StorageTest, AnEpisodeCanEndStopped) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  store.EndEpisode(f.episode, {.status = EpisodeStatus::kStopped, .steps = 3, .coverage = 0.2});
  EXPECT_EQ(store.GetEpisode(f.episode)->status, EpisodeStatus::kStopped);
  EXPECT_EQ(store.database().QueryText("SELECT status FROM episodes"), "stopped");
  EXPECT_EQ(ParseEpisodeStatus("stopped"), EpisodeStatus::kStopped);
  store.AmendStoppedEpisode(
      f.episode,
      {.status = EpisodeStatus::kStopped, .steps = 4, .path_m = 12.5, .true_coverage = 0.25});
  const StoredEpisode amended = *store.GetEpisode(f.episode);
  EXPECT_EQ(amended.status, EpisodeStatus::kStopped);
  EXPECT_EQ(amended.steps, 4);
  EXPECT_EQ(amended.true_coverage, 0.25);
  EXPECT_EQ(amended.coverage, 0.2) << "the server's own coverage at the stop stays";
  const Fixture running = MakeRunningEpisode(store);
  EXPECT_THROW(store.AmendStoppedEpisode(running.episode, {.status = EpisodeStatus::kStopped}),
               StorageError);
}

TEST_F(StorageTest, MigratesASchema4DatabaseToVersion5KeepingItsEpisodes) {
  const fs::path path = Path("v4.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(4));
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 4);
    db.Execute(R"sql(
INSERT INTO runs VALUES (1, '2025-01-01T00:00:00.000Z', NULL, 'cost', 'office', '{}', 'lab',
                         'running');
INSERT INTO episodes (id, run_id, episode_index, seed, started_at, ended_at, status, steps,
                      strategy, world)
  VALUES (1, 1, 0, 5, '2025-01-01T00:00:01.000Z', '2025-01-01T00:00:09.000Z', 'stalled', 7,
          'voronoi', 'hall'),
         (2, 1, 1, 6, '2025-01-01T00:00:10.000Z', NULL, 'running', NULL, NULL, NULL);
INSERT INTO robots VALUES (1, 1, 0, 'robot0', '{}');
)sql");
  }
  RunStore store(path);
  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  EXPECT_EQ(db.QueryText("PRAGMA integrity_check"), "ok");
  EXPECT_FALSE(db.Prepare("PRAGMA foreign_key_check").Step());
  const std::optional<StoredEpisode> first = store.GetEpisode(EpisodeId{1});
  ASSERT_TRUE(first);
  EXPECT_EQ(first->status, EpisodeStatus::kStalled);
  EXPECT_EQ(first->steps, 7);
  EXPECT_EQ(first->strategy, "voronoi");
  EXPECT_EQ(first->world, "hall");
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM robots WHERE episode_id = 1"), 1);
  store.EndEpisode(EpisodeId{2}, {.status = EpisodeStatus::kStopped, .steps = 1});
  EXPECT_EQ(store.GetEpisode(EpisodeId{2})->status, EpisodeStatus::kStopped);
}

TEST_F(StorageTest, MigratesASchema5DatabaseToVersion6WhereEpisodesMayEndReturnedHome) {
  const fs::path path = Path("v5.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(5));
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 5);
    db.Execute(R"sql(
INSERT INTO runs VALUES (1, '2025-01-01T00:00:00.000Z', NULL, 'cost', 'office', '{}', 'lab',
                         'running');
INSERT INTO episodes (id, run_id, episode_index, seed, started_at, ended_at, status, steps)
  VALUES (1, 1, 0, 5, '2025-01-01T00:00:01.000Z', '2025-01-01T00:00:09.000Z', 'stopped', 4),
         (2, 1, 1, 6, '2025-01-01T00:00:10.000Z', NULL, 'running', NULL);
INSERT INTO robots VALUES (1, 1, 0, 'robot0', '{}');
)sql");
    EXPECT_THROW(db.Execute("UPDATE episodes SET status = 'returned_home' WHERE id = 2"),
                 StorageError);
  }
  RunStore store(path);
  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  EXPECT_EQ(db.QueryText("PRAGMA integrity_check"), "ok");
  EXPECT_FALSE(db.Prepare("PRAGMA foreign_key_check").Step());
  EXPECT_EQ(store.GetEpisode(EpisodeId{1})->status, EpisodeStatus::kStopped);
  EXPECT_EQ(store.GetEpisode(EpisodeId{1})->steps, 4);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM robots WHERE episode_id = 1"), 1);
  store.EndEpisode(EpisodeId{2}, {.status = EpisodeStatus::kReturnedHome, .steps = 2});
  EXPECT_EQ(store.GetEpisode(EpisodeId{2})->status, EpisodeStatus::kReturnedHome);
  EXPECT_EQ(db.QueryText("SELECT status FROM episodes WHERE id = 2"), "returned_home");
  EXPECT_EQ(ParseEpisodeStatus("returned_home"), EpisodeStatus::kReturnedHome);
}

TEST_F(StorageTest, ForeignKeysAreEnforced) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  EXPECT_THROW(store.BeginEpisode(RunId{f.run.value + 9}, 0, 1), StorageError);
  EXPECT_THROW(store.AddRobot(EpisodeId{f.episode.value + 9}, 0, "r", {}), StorageError);
  EXPECT_THROW(store.RecordStepMetrics(EpisodeId{f.episode.value + 9}, {}), StorageError);
  EXPECT_THROW(store.SaveMapSnapshot(EpisodeId{f.episode.value + 9}, 0, OccupancyGrid()),
               StorageError);
  EXPECT_THROW(store.SaveCheckpoint({.name = "x", .algo = "y", .run = RunId{999}}, {}),
               StorageError);

  // A decision's robot must belong to the decision's episode, even through raw SQL.
  const EpisodeId other = store.BeginEpisode(f.run, 1, 1);
  const StoredRobotId robot_of_other = store.AddRobot(other, 0, "r", {});
  Statement insert = store.database().Prepare(
      "INSERT INTO decisions (episode_id, robot_id, step, stamp_s, pose_x, pose_y, pose_yaw, "
      "decided_at) VALUES (?1, ?2, 0, 0, 0, 0, 0, 'now')");
  insert.BindInt(1, f.episode.value).BindInt(2, robot_of_other.value);
  try {
    insert.Run();
    FAIL() << "a decision for a robot of another episode was stored";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("FOREIGN KEY constraint failed"));
  }
  EXPECT_FALSE(store.database().Prepare("PRAGMA foreign_key_check").Step());
}

TEST_F(StorageTest, RobotRoundTrip) {
  RunStore store(Path("v.db"));
  const RunId run = store.CreateRun({.strategy = "cost", .world = "hall"});
  const EpisodeId episode = store.BeginEpisode(run, 0, 1);
  RobotSpec spec;
  spec.radius = 0.2;
  spec.max_linear_speed = 0.26;
  spec.lidar.beams = 360;
  spec.lidar.range_max = 3.5;
  spec.lidar.range_noise_stddev = 0.01;
  const StoredRobotId b = store.AddRobot(episode, 1, "tb3_1", spec);
  const StoredRobotId a = store.AddRobot(episode, 0, "tb3_0", RobotSpec{});
  EXPECT_THROW(store.AddRobot(episode, 1, "again", spec), StorageError);
  const std::vector<StoredRobot> robots = store.ListRobots(episode);
  ASSERT_EQ(robots.size(), 2u);
  EXPECT_EQ(robots[0].id, a);
  EXPECT_EQ(robots[0].name, "tb3_0");
  EXPECT_EQ(robots[1].id, b);
  EXPECT_EQ(robots[1].index, 1);
  EXPECT_EQ(robots[1].episode, episode);
  EXPECT_EQ(robots[1].spec.radius, 0.2);
  EXPECT_EQ(robots[1].spec.max_linear_speed, 0.26);
  EXPECT_EQ(robots[1].spec.max_angular_accel, RobotSpec{}.max_angular_accel);
  EXPECT_EQ(robots[1].spec.lidar.beams, 360);
  EXPECT_EQ(robots[1].spec.lidar.angle_min, RobotSpec{}.lidar.angle_min);
  EXPECT_EQ(robots[1].spec.lidar.range_max, 3.5);
  EXPECT_EQ(robots[1].spec.lidar.range_noise_stddev, 0.01);
}

TEST_F(StorageTest, DecisionRoundTrip) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const NewDecision with_target = DecisionAt(f.episode, 1, 3);
  NewDecision without_target = DecisionAt(f.episode, 0, 4);
  without_target.target.reset();
  without_target.cell.clear();
  const DecisionId a = store.RecordDecision(with_target);
  const DecisionId b = store.RecordDecision(without_target);
  store.SetDecisionOutcome(a, GoalStatus::kReached, 9.75);

  const std::vector<StoredDecision> decisions = store.ListDecisions(f.episode);
  ASSERT_EQ(decisions.size(), 2u);
  const StoredDecision& d = decisions[0];
  EXPECT_EQ(d.id, a);
  EXPECT_EQ(d.episode, f.episode);
  EXPECT_EQ(d.robot_index, 1);
  EXPECT_EQ(d.robot_name, "robot1");
  EXPECT_EQ(d.step, 3);
  EXPECT_EQ(d.stamp_s, with_target.stamp_s);
  EXPECT_EQ(d.pose, with_target.pose);
  EXPECT_EQ(d.target, with_target.target);
  EXPECT_EQ(d.cell, with_target.cell);
  EXPECT_EQ(d.outcome, GoalStatus::kReached);
  EXPECT_EQ(d.outcome_stamp_s, 9.75);
  EXPECT_FALSE(d.decided_at.empty());
  EXPECT_EQ(decisions[1].id, b);
  EXPECT_EQ(decisions[1].target, std::nullopt);
  EXPECT_TRUE(decisions[1].cell.empty());
  EXPECT_EQ(decisions[1].outcome, std::nullopt);

  store.SetDecisionOutcome(a, GoalStatus::kTimedOut, 10.0);
  EXPECT_EQ(store.ListDecisions(f.episode)[0].outcome, GoalStatus::kTimedOut);
  EXPECT_THROW(store.SetDecisionOutcome(DecisionId{b.value + 1}, GoalStatus::kBlocked, 1.0),
               StorageError);
  EXPECT_THROW(store.SetDecisionOutcome(a, GoalStatus::kActive, 1.0), StorageError);
}

TEST_F(StorageTest, DecisionRecordsKeepTheirReasonCellKindAndGeodesicCell) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const GridGeometry geometry(0.05, {-2.5, 1.25}, {300, 200});
  DecisionRecord record;
  record.robot = RobotId(1);
  record.target = Point2{1.0, 2.0};
  record.pose = {0.5, 0.25, -1.0};
  record.cell = DecisionCell::Geodesic({{3, 4}, {4, 4}, {9, 4}, {0, 199}});
  record.out_of_time = true;
  store.RecordDecision(ToNewDecision(f.episode, 2, 1.5, record, geometry));
  for (const NoTargetReason reason :
       {NoTargetReason::kDone, NoTargetReason::kNoFrontier, NoTargetReason::kOutOfTime,
        NoTargetReason::kPaused, NoTargetReason::kStopped, NoTargetReason::kOutOfService,
        NoTargetReason::kReturnedHome}) {
    DecisionRecord none = NoTarget(RobotId(0), reason);
    store.RecordDecision(ToNewDecision(f.episode, 3, 2.0, none, geometry));
  }
  const std::vector<StoredDecision> stored = store.ListDecisions(f.episode);
  ASSERT_EQ(stored.size(), 8u);
  EXPECT_EQ(stored[0].cell_kind, CellKind::kGeodesic);
  EXPECT_EQ(stored[0].cell_runs, record.cell.runs);
  EXPECT_EQ(stored[0].cell_geometry, geometry);
  EXPECT_TRUE(stored[0].cell.empty());
  EXPECT_EQ(stored[0].no_target, NoTargetReason::kNone);
  EXPECT_TRUE(stored[0].out_of_time);
  EXPECT_EQ(stored[0].pose, record.pose);
  for (size_t k = 1; k < stored.size(); ++k) {
    EXPECT_EQ(stored[k].target, std::nullopt);
    EXPECT_EQ(stored[k].no_target, static_cast<NoTargetReason>(k)) << k;
    EXPECT_EQ(stored[k].cell_kind, CellKind::kNone);
  }
  EXPECT_EQ(store.database().QueryText(
                "SELECT json_extract(cell, '$.runs[0]') FROM decisions WHERE id = 1"),
            "[4,3,5]");
  // A target with a reason, and a cell that is not its kind, are refused.
  NewDecision bad = ToNewDecision(f.episode, 4, 2.0, record, geometry);
  bad.no_target = NoTargetReason::kDone;
  EXPECT_THROW(store.RecordDecision(bad), StorageError);
  bad = ToNewDecision(f.episode, 4, 2.0, record, geometry);
  bad.cell_kind = CellKind::kNone;
  EXPECT_THROW(store.RecordDecision(bad), StorageError);
}

TEST_F(StorageTest, ADecisionKeepsItsFrameAndASchema7DatabaseReadsAsMap) {
  const fs::path path = Path("v7.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(7));
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 7);
    db.Execute(R"sql(
INSERT INTO runs VALUES (1, '2025-01-01T00:00:00.000Z', NULL, 'cost', 'office', '{}', 'lab',
                         'running');
INSERT INTO episodes (id, run_id, episode_index, seed, started_at, status)
  VALUES (1, 1, 0, 5, '2025-01-01T00:00:01.000Z', 'running');
INSERT INTO robots VALUES (1, 1, 0, 'robot0', '{}');
INSERT INTO decisions (episode_id, robot_id, step, stamp_s, pose_x, pose_y, pose_yaw, target_x,
                       target_y, decided_at)
  VALUES (1, 1, 1, 0.5, 0.0, 0.0, 0.0, 1.0, 2.0, '2025-01-01T00:00:02.000Z');
)sql");
  }
  RunStore store(path);
  EXPECT_EQ(store.database().QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  DecisionRecord odom;
  odom.robot = RobotId(0);
  odom.target = Point2{-1.0, 3.0};
  odom.frame = GoalFrame::kOdom;
  store.RecordDecision(ToNewDecision(EpisodeId{1}, 2, 1.0, odom, GridGeometry()));
  const std::vector<StoredDecision> stored = store.ListDecisions(EpisodeId{1});
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[0].frame, GoalFrame::kMap);
  EXPECT_EQ(stored[1].frame, GoalFrame::kOdom);
  EXPECT_EQ(store.database().QueryText("SELECT frame FROM decisions WHERE id = 2"), "odom");
  EXPECT_THROW(store.database().Execute("UPDATE decisions SET frame = 'base_link' WHERE id = 2"),
               StorageError);
}

// Schema 9 (issue 14): a robot's frame (an odom robot's poses are in its own odom frame) and
// the server's estimates of that frame; robots of a schema 8 file read as map, and an estimate
// goes only to a robot of the running episode, with finite values.
TEST_F(StorageTest, ARobotKeepsItsFrameAndItsAlignmentsAndASchema8DatabaseReadsAsMap) {
  const fs::path path = Path("v8.db");
  {
    Database db(path);
    EnsureSchema(db, VorexMigrations().first(8));
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 8);
    db.Execute(R"sql(
INSERT INTO runs VALUES (1, '2025-01-01T00:00:00.000Z', NULL, 'cost', 'office', '{}', 'lab',
                         'running');
INSERT INTO episodes (id, run_id, episode_index, seed, started_at, status)
  VALUES (1, 1, 0, 5, '2025-01-01T00:00:01.000Z', 'running');
INSERT INTO robots VALUES (1, 1, 0, 'robot0', '{}');
)sql");
  }
  RunStore store(path);
  EXPECT_EQ(store.database().QueryInt("PRAGMA user_version"), LatestSchemaVersion());
  store.AddRobot(EpisodeId{1}, 1, "robot1", RobotSpec{}, GoalFrame::kOdom);
  const std::vector<StoredRobot> robots = store.ListRobots(EpisodeId{1});
  ASSERT_EQ(robots.size(), 2u);
  EXPECT_EQ(robots[0].frame, GoalFrame::kMap);
  EXPECT_EQ(robots[1].frame, GoalFrame::kOdom);

  store.RecordAlignment(EpisodeId{1}, {1, {true, {3.0, -1.0, 0.5}, 0.7, 0.98, 1, 12.5}});
  store.RecordAlignment(EpisodeId{1}, {1, {false, {}, 0.0, 0.0, 2, 20.0}});
  const std::vector<StoredAlignment> alignments = store.ListAlignments(EpisodeId{1});
  ASSERT_EQ(alignments.size(), 2u);
  EXPECT_EQ(alignments[0].robot_index, 1);
  EXPECT_TRUE(alignments[0].alignment.aligned);
  EXPECT_EQ(alignments[0].alignment.map_from_odom.x, 3.0);
  EXPECT_EQ(alignments[0].alignment.map_from_odom.yaw, 0.5);
  EXPECT_EQ(alignments[0].alignment.stamp_s, 12.5);
  EXPECT_EQ(alignments[0].alignment.revision, 1);
  EXPECT_FALSE(alignments[1].alignment.aligned);
  // The same revision twice, an unknown robot, a value that is not finite.
  EXPECT_THROW(store.RecordAlignment(EpisodeId{1}, {1, {true, {}, 0.5, 0.9, 2, 21.0}}),
               StorageError);
  try {
    store.RecordAlignment(EpisodeId{1}, {7, {true, {}, 0.5, 0.9, 1, 21.0}});
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("robot 7 is not registered"));
  }
  EXPECT_THROW(
      store.RecordAlignment(EpisodeId{1}, {1, {true, {std::nan(""), 0, 0}, 0.5, 0.9, 3, 21.0}}),
      StorageError);
  EXPECT_THROW(store.database().Execute("UPDATE robots SET frame = 'base_link' WHERE id = 1"),
               StorageError);
  EXPECT_EQ(store.ListAlignments(EpisodeId{1}).size(), 2u);
}

TEST_F(StorageTest, RecordDecisionRejectsBadDecisionsWithClearErrors) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  try {
    store.RecordDecision(DecisionAt(f.episode, 5, 0));
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("robot 5 is not registered"));
  }
  NewDecision nan_pose = DecisionAt(f.episode, 0, 0);
  nan_pose.pose.x = std::nan("");
  EXPECT_THROW(store.RecordDecision(nan_pose), StorageError);
  NewDecision infinite_target = DecisionAt(f.episode, 0, 0);
  infinite_target.target->y = std::numeric_limits<double>::infinity();
  EXPECT_THROW(store.RecordDecision(infinite_target), StorageError);
  EXPECT_THROW(store.RecordDecision(DecisionAt(EpisodeId{999}, 0, 0)), StorageError);

  store.EndEpisode(f.episode, {.status = EpisodeStatus::kSuccess});
  try {
    store.RecordDecision(DecisionAt(f.episode, 0, 0));
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is success"));
  }
  EXPECT_TRUE(store.ListDecisions(f.episode).empty());
}

TEST_F(StorageTest, StepMetricsRoundTripAndTheLastWriteOfAStepWins) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  store.RecordStepMetrics(
      f.episode,
      {.step = 2, .stamp_s = 8, .coverage = 0.3, .explored_m2 = 30, .true_coverage = 0.28});
  store.RecordStepMetrics(f.episode, {.step = 1, .stamp_s = 4, .coverage = 0.1, .explored_m2 = 10});
  store.RecordStepMetrics(
      f.episode,
      {.step = 2, .stamp_s = 9, .coverage = 0.35, .explored_m2 = 35, .true_coverage = 0.33});
  const std::vector<StepMetrics> metrics = store.ListStepMetrics(f.episode);
  ASSERT_EQ(metrics.size(), 2u);
  EXPECT_EQ(metrics[0].step, 1);
  EXPECT_EQ(metrics[0].true_coverage, std::nullopt);
  EXPECT_EQ(metrics[1].step, 2);
  EXPECT_EQ(metrics[1].stamp_s, 9);
  EXPECT_EQ(metrics[1].coverage, 0.35);
  EXPECT_EQ(metrics[1].explored_m2, 35);
  EXPECT_EQ(metrics[1].true_coverage, 0.33);
}

OccupancyGrid RandomGrid(uint32_t seed, GridGeometry geometry) {
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> value(-128, 127);
  std::vector<int8_t> cells(static_cast<size_t>(geometry.cell_count()));
  for (int8_t& c : cells) c = static_cast<int8_t>(value(random));
  return OccupancyGrid(geometry, std::move(cells));
}

TEST_F(StorageTest, MapSnapshotsRoundTripBitForBit) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const OccupancyGrid early = RandomGrid(1, GridGeometry(0.05, {-3.2, 1.7}, {37, 23}));
  const OccupancyGrid late = RandomGrid(2, GridGeometry(0.1, {-0.05, -12.5}, {211, 97}));
  const OccupancyGrid replaced = RandomGrid(3, GridGeometry(0.1, {-0.05, -12.5}, {211, 97}));
  store.SaveMapSnapshot(f.episode, 3, early);
  store.SaveMapSnapshot(f.episode, 10, replaced);
  store.SaveMapSnapshot(f.episode, 10, late);

  const auto at3 = store.LoadMapSnapshot(f.episode, 3);
  ASSERT_TRUE(at3);
  EXPECT_EQ(at3->step, 3);
  EXPECT_EQ(at3->grid.geometry(), early.geometry());
  EXPECT_EQ(at3->grid.data(), early.data());
  const auto latest = store.LoadMapSnapshot(f.episode);
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->step, 10);
  EXPECT_EQ(latest->grid.geometry(), late.geometry());
  EXPECT_EQ(latest->grid.data(), late.data());
  // Between two snapshots: the map as it was, i.e. the earlier one.
  const auto at4 = store.LoadMapSnapshot(f.episode, 4);
  ASSERT_TRUE(at4);
  EXPECT_EQ(at4->step, 3);
  EXPECT_EQ(at4->grid.data(), early.data());
  EXPECT_EQ(store.LoadMapSnapshot(f.episode, 2), std::nullopt);

  const OccupancyGrid empty(GridGeometry(0.05, {0, 0}, {0, 0}));
  store.SaveMapSnapshot(f.episode, 11, empty);
  EXPECT_EQ(store.LoadMapSnapshot(f.episode)->grid.geometry(), empty.geometry());
  EXPECT_TRUE(store.LoadMapSnapshot(f.episode)->grid.data().empty());
}

// A map as a merged map looks: long runs of unknown, free and occupied cells.
OccupancyGrid BuildingGrid(int explored_rows, GridGeometry geometry) {
  std::vector<int8_t> cells(static_cast<size_t>(geometry.cell_count()), -1);
  const int width = geometry.width();
  for (int y = 0; y < std::min(explored_rows, geometry.height()); ++y) {
    for (int x = 0; x < width; ++x) {
      cells[static_cast<size_t>(y * width + x)] = (x % 40 < 2 || y % 30 < 2) ? 100 : 0;
    }
  }
  return OccupancyGrid(geometry, std::move(cells));
}

TEST_F(StorageTest, MapSnapshotsAreStoredCompressedAndOnlyWhenTheMapChanged) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const GridGeometry geometry(0.05, {-10, -10}, {400, 300});
  const OccupancyGrid a = BuildingGrid(100, geometry);
  const OccupancyGrid b = BuildingGrid(180, geometry);
  // Same cells, other origin: a changed map.
  const OccupancyGrid a_moved(GridGeometry(0.05, {-10, -9.95}, {400, 300}), a.data());
  EXPECT_TRUE(store.SaveMapSnapshot(f.episode, 1, a));
  EXPECT_FALSE(store.SaveMapSnapshot(f.episode, 2, a)) << "unchanged since step 1";
  EXPECT_TRUE(store.SaveMapSnapshot(f.episode, 5, b));
  EXPECT_FALSE(store.SaveMapSnapshot(f.episode, 5, b));
  EXPECT_FALSE(store.SaveMapSnapshot(f.episode, 6, b));
  EXPECT_TRUE(store.SaveMapSnapshot(f.episode, 7, a));
  EXPECT_TRUE(store.SaveMapSnapshot(f.episode, 8, a_moved));
  // Another episode's snapshots are not compared with this one's.
  const EpisodeId other = store.BeginEpisode(f.run, 1, 9);
  EXPECT_TRUE(store.SaveMapSnapshot(other, 1, a));

  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM map_snapshots"), 5);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM map_snapshots WHERE encoding <> 'zlib'"), 0);
  const int64_t largest = db.QueryInt("SELECT max(length(data)) FROM map_snapshots");
  EXPECT_LT(largest * 20, geometry.cell_count()) << "compressed " << largest << " bytes";

  const auto at2 = store.LoadMapSnapshot(f.episode, 2);
  ASSERT_TRUE(at2);
  EXPECT_EQ(at2->step, 1);
  EXPECT_EQ(at2->grid.data(), a.data());
  EXPECT_EQ(store.LoadMapSnapshot(f.episode, 6)->grid.data(), b.data());
  EXPECT_EQ(store.LoadMapSnapshot(f.episode, 7)->grid.data(), a.data());
  const auto last = store.LoadMapSnapshot(f.episode);
  EXPECT_EQ(last->step, 8);
  EXPECT_EQ(last->grid.geometry(), a_moved.geometry());
  EXPECT_EQ(last->grid.data(), a.data());
}

TEST_F(StorageTest, AnEqualCrcDoesNotHideAChangedMap) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const GridGeometry geometry(0.1, {0, 0}, {64, 64});
  const OccupancyGrid a = BuildingGrid(20, geometry);
  const OccupancyGrid b = BuildingGrid(40, geometry);
  ASSERT_TRUE(store.SaveMapSnapshot(f.episode, 1, a));
  // Make the stored CRC the one of "b": the cells themselves must still decide.
  Statement forge = store.database().Prepare("UPDATE map_snapshots SET cells_crc32 = ?1");
  forge.BindInt(
      1, CellsCrc32(std::span(reinterpret_cast<const uint8_t*>(b.data().data()), b.data().size())));
  forge.Run();
  EXPECT_TRUE(store.SaveMapSnapshot(f.episode, 2, b));
  EXPECT_EQ(store.LoadMapSnapshot(f.episode, 2)->grid.data(), b.data());
}

TEST_F(StorageTest, ACorruptMapSnapshotIsDetectedOnLoad) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  ASSERT_TRUE(store.SaveMapSnapshot(f.episode, 1, BuildingGrid(30, {0.1, {0, 0}, {90, 70}})));
  Database& db = store.database();
  db.Execute("UPDATE map_snapshots SET data = substr(data, 1, length(data) - 5)");
  try {
    store.LoadMapSnapshot(f.episode);
    FAIL() << "a truncated snapshot loaded";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("corrupt"));
    EXPECT_THAT(e.what(), HasSubstr("step 1"));
  }
  ASSERT_TRUE(store.SaveMapSnapshot(f.episode, 2, BuildingGrid(35, {0.1, {0, 0}, {90, 70}})));
  db.Execute(
      "UPDATE map_snapshots SET cells_crc32 = (cells_crc32 + 1) % 4294967296 WHERE step = 2");
  try {
    store.LoadMapSnapshot(f.episode);
    FAIL() << "a snapshot that does not match its CRC loaded";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("CRC-32"));
  }
}

TEST_F(StorageTest, CheckpointsRoundTripBitForBit) {
  RunStore store(Path("v.db"));
  const RunId run = store.CreateRun({.strategy = "vrmatd3", .world = "office"});
  std::mt19937 random(11);
  std::vector<uint8_t> weights(3 * 1024 * 1024 + 17);
  for (uint8_t& b : weights) b = static_cast<uint8_t>(random());
  const std::vector<uint8_t> newer = {0, 0, 0, 1, 0, 255};

  const CheckpointId first = store.SaveCheckpoint({.name = "office",
                                                   .algo = "vrmatd3",
                                                   .episode = 1000,
                                                   .config_json = R"({"lr":2.5e-4})",
                                                   .run = run},
                                                  weights);
  const CheckpointId second =
      store.SaveCheckpoint({.name = "office", .algo = "vrmatd3", .episode = 2000}, newer);
  const CheckpointId empty = store.SaveCheckpoint({.name = "empty", .algo = "none"}, {});

  const auto loaded = store.LoadCheckpoint(first);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->bytes, weights);
  EXPECT_EQ(loaded->info.name, "office");
  EXPECT_EQ(loaded->info.algo, "vrmatd3");
  EXPECT_EQ(loaded->info.episode, 1000);
  EXPECT_EQ(loaded->info.run, run);
  EXPECT_EQ(loaded->info.config_json, R"({"lr":2.5e-4})");
  EXPECT_EQ(loaded->info.size, static_cast<int64_t>(weights.size()));
  EXPECT_EQ(loaded->info.sha256, Sha256Hex(weights));

  const auto latest = store.LoadLatestCheckpoint("office");
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->info.id, second);
  EXPECT_EQ(latest->bytes, newer);
  EXPECT_EQ(latest->info.run, std::nullopt);
  EXPECT_TRUE(store.LoadCheckpoint(empty)->bytes.empty());
  EXPECT_EQ(store.LoadLatestCheckpoint("nope"), std::nullopt);
  EXPECT_EQ(store.LoadCheckpoint(CheckpointId{999}), std::nullopt);

  const std::vector<CheckpointInfo> list = store.ListCheckpoints();
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list[0].id, first);
  EXPECT_EQ(list[2].id, empty);
  EXPECT_EQ(list[2].sha256, Sha256Hex({}));
}

TEST_F(StorageTest, ACorruptedCheckpointIsDetectedOnLoad) {
  RunStore store(Path("v.db"));
  const CheckpointId id =
      store.SaveCheckpoint({.name = "c", .algo = "a"}, std::vector<uint8_t>(1000, 7));
  // Same length, different bytes: passes the table's CHECK, fails the SHA-256.
  store.database().Execute("UPDATE checkpoints SET blob = zeroblob(size)");
  try {
    store.LoadCheckpoint(id);
    FAIL() << "corrupt bytes loaded";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr("corrupt"));
  }
}

TEST_F(StorageTest, MarkInterruptedClosesWhatAPreviousProcessLeftRunning) {
  const fs::path path = Path("v.db");
  Fixture open;
  RunId done;
  {
    RunStore store(path, SteppingClock());
    done = store.CreateRun({.strategy = "cost", .world = "hall"});
    store.FinishRun(done);
    open = MakeRunningEpisode(store);
    store.RecordDecision(DecisionAt(open.episode, 0, 1));
    store.RecordStepMetrics(open.episode, {.step = 1, .coverage = 0.2, .true_coverage = 0.19});
    store.RecordStepMetrics(open.episode, {.step = 2, .coverage = 0.4, .true_coverage = 0.38});
    store.RecordDecision(DecisionAt(open.episode, 1, 2));
  }  // the process "dies" here
  RunStore store(path);
  const std::vector<StoredDecision> decisions = store.ListDecisions(open.episode);
  ASSERT_EQ(decisions.size(), 2u);

  const InterruptedCounts counts = store.MarkInterrupted();
  EXPECT_EQ(counts.runs, 1);
  EXPECT_EQ(counts.episodes, 1);
  const auto details = store.GetRun(open.run);
  EXPECT_EQ(details->run.status, RunStatus::kInterrupted);
  const StoredEpisode& e = details->episodes.at(0);
  EXPECT_EQ(e.status, EpisodeStatus::kInterrupted);
  EXPECT_EQ(e.ended_at, decisions[1].decided_at) << "its last sign of life";
  EXPECT_EQ(details->run.ended_at, e.ended_at);
  EXPECT_EQ(e.steps, 2);
  EXPECT_EQ(e.coverage, 0.4);
  EXPECT_EQ(e.true_coverage, 0.38);
  EXPECT_EQ(e.path_m, std::nullopt);
  EXPECT_EQ(store.GetRun(done)->run.status, RunStatus::kFinished);

  const InterruptedCounts again = store.MarkInterrupted();
  EXPECT_EQ(again.runs, 0);
  EXPECT_EQ(again.episodes, 0);
}

TEST_F(StorageTest, AnEpisodeCheckpointIsReplacedKeepsItsMapAndGoesWithTheEpisodesEnd) {
  RunStore store(Path("c.db"));
  const Fixture f = MakeRunningEpisode(store);
  EXPECT_FALSE(store.LoadEpisodeCheckpoint(f.episode));
  EXPECT_FALSE(store.FindResumableEpisode());
  const std::vector<uint8_t> state1 = Bytes("state of round 3"), map(100000, 7);
  store.SaveEpisodeCheckpoint(f.episode, 3, state1, map);
  std::vector<uint8_t> state2(5000);
  for (size_t i = 0; i < state2.size(); ++i) state2[i] = static_cast<uint8_t>(i * 31 % 251);
  store.SaveEpisodeCheckpoint(f.episode, 4, state2);  // no map: round 3's stays
  const std::optional<EpisodeCheckpoint> c = store.LoadEpisodeCheckpoint(f.episode);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->round, 4);
  EXPECT_EQ(c->state, state2);
  EXPECT_EQ(c->map_round, 3);
  EXPECT_EQ(c->map, map);
  EXPECT_LT(store.database().QueryInt("SELECT length(map) FROM episode_checkpoints"), 1000)
      << "stored compressed";

  const std::optional<ResumableEpisode> r = store.FindResumableEpisode();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->run, f.run);
  EXPECT_EQ(r->episode.id, f.episode);
  EXPECT_EQ(r->checkpoint.state, state2);

  store.EndEpisode(f.episode, {.status = EpisodeStatus::kSuccess, .steps = 4});
  EXPECT_FALSE(store.LoadEpisodeCheckpoint(f.episode)) << "an ended episode resumes never";
  EXPECT_EQ(store.database().QueryInt("SELECT count(*) FROM episode_checkpoints"), 0);
  EXPECT_THROW(store.SaveEpisodeCheckpoint(f.episode, 5, state1), StorageError);
}

TEST_F(StorageTest, MarkInterruptedCanKeepTheEpisodeADaemonResumes) {
  const fs::path path = Path("k.db");
  Fixture resumed, other;
  {
    RunStore store(path, SteppingClock());
    other = MakeRunningEpisode(store);
    resumed = MakeRunningEpisode(store);
    store.SaveEpisodeCheckpoint(other.episode, 1, Bytes("old"));
    store.SaveEpisodeCheckpoint(resumed.episode, 2, Bytes("new"));
  }  // the daemon is killed
  RunStore store(path, SteppingClock());
  const std::optional<ResumableEpisode> r = store.FindResumableEpisode();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->episode.id, resumed.episode) << "the newest checkpoint";
  const InterruptedCounts counts = store.MarkInterrupted(r->episode.id);
  EXPECT_EQ(counts.runs, 1);
  EXPECT_EQ(counts.episodes, 1);
  EXPECT_EQ(store.GetRun(resumed.run)->run.status, RunStatus::kRunning);
  EXPECT_EQ(store.GetEpisode(resumed.episode)->status, EpisodeStatus::kRunning);
  EXPECT_EQ(store.GetEpisode(other.episode)->status, EpisodeStatus::kInterrupted);
  EXPECT_FALSE(store.LoadEpisodeCheckpoint(other.episode)) << "deleted with its episode's end";
  EXPECT_TRUE(store.LoadEpisodeCheckpoint(resumed.episode));
  EXPECT_THROW(store.MarkInterrupted(other.episode), StorageError) << "not running";

  store.database().Execute("UPDATE episode_checkpoints SET state = x'00ff'");
  EXPECT_THROW(store.LoadEpisodeCheckpoint(resumed.episode), StorageError);
  store.MarkInterrupted();
  EXPECT_FALSE(store.FindResumableEpisode());
}

TEST_F(StorageTest, FinishRunInterruptsItsOpenEpisodes) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  const EpisodeId ended = store.BeginEpisode(f.run, 1, 2);
  store.EndEpisode(ended, {.status = EpisodeStatus::kNoFrontier, .steps = 3});
  store.FinishRun(f.run, RunStatus::kInterrupted);
  EXPECT_EQ(store.GetEpisode(f.episode)->status, EpisodeStatus::kInterrupted);
  EXPECT_EQ(store.GetEpisode(ended)->status, EpisodeStatus::kNoFrontier);
  EXPECT_EQ(store.GetRun(f.run)->run.status, RunStatus::kInterrupted);
  EXPECT_THROW(store.FinishRun(f.run, RunStatus::kRunning), StorageError);
}

// --- Retention -------------------------------------------------------------------------------

// A wall clock the test sets: "*now" is what the store reads.
RunStoreOptions SettableClock(std::shared_ptr<std::chrono::system_clock::time_point> now) {
  RunStoreOptions options;
  options.clock = [now] { return *now; };
  return options;
}

constexpr std::chrono::sys_days kDay0 = std::chrono::year{2025} / 3 / 1;

// Runs that ended on the given days after kDay0 (each with one episode, a decision and a map
// snapshot), then one still running; the clock is left at "today".
std::vector<RunId> RunsEndedOn(RunStore& store, std::chrono::system_clock::time_point& clock,
                               const std::vector<int>& days, int today) {
  std::vector<RunId> runs;
  for (int day : days) {
    clock = kDay0 + std::chrono::days(day);
    const Fixture f = MakeRunningEpisode(store);
    store.RecordDecision(DecisionAt(f.episode, 0, 1));
    store.SaveMapSnapshot(f.episode, 1, BuildingGrid(5, {0.1, {0, 0}, {20, 10}}));
    store.EndEpisode(f.episode, {.status = EpisodeStatus::kSuccess, .steps = 1});
    clock += std::chrono::hours(2);
    store.FinishRun(f.run);
    runs.push_back(f.run);
  }
  clock = kDay0 + std::chrono::days(today);
  runs.push_back(MakeRunningEpisode(store).run);
  return runs;
}

std::vector<RunId> IdsOf(const std::vector<StoredRun>& runs) {
  std::vector<RunId> ids;
  for (const StoredRun& r : runs) ids.push_back(r.id);
  return ids;
}

TEST_F(StorageTest, PruneKeepsTheNewestRunsAndNeverARunningOne) {
  auto now = std::make_shared<std::chrono::system_clock::time_point>();
  RunStore store(Path("v.db"), SettableClock(now));
  const std::vector<RunId> r = RunsEndedOn(store, *now, {0, 1, 2, 3, 4}, 5);
  const CheckpointId checkpoint =
      store.SaveCheckpoint({.name = "c", .algo = "a", .run = r[0]}, Bytes("weights"));

  const PruneResult dry = store.Prune({.keep_runs = 2, .dry_run = true});
  EXPECT_EQ(dry.runs, (std::vector<RunId>{r[0], r[1], r[2]}));
  EXPECT_EQ(dry.episodes, 3);
  EXPECT_EQ(dry.decisions, 3);
  EXPECT_EQ(dry.map_snapshots, 3);
  EXPECT_EQ(store.ListRuns().size(), 6u) << "a dry run deletes nothing";

  const PruneResult done = store.Prune({.keep_runs = 2});
  EXPECT_EQ(done.runs, dry.runs);
  EXPECT_EQ(done.decisions, 3);
  // The two newest ended runs and the running one (not counted among the two).
  EXPECT_EQ(IdsOf(store.ListRuns()), (std::vector<RunId>{r[3], r[4], r[5]}));
  Database& db = store.database();
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM episodes"), 3);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM decisions"), 2);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM map_snapshots"), 2);
  EXPECT_EQ(db.QueryInt("SELECT count(*) FROM robots"), 6);
  EXPECT_FALSE(db.Prepare("PRAGMA foreign_key_check").Step());
  // A checkpoint outlives the run that trained it.
  EXPECT_EQ(store.LoadCheckpoint(checkpoint)->info.run, std::nullopt);

  EXPECT_TRUE(store.Prune({.keep_runs = 0}).runs.size() == 2u);
  EXPECT_EQ(IdsOf(store.ListRuns()), (std::vector<RunId>{r[5]})) << "the running run stays";
  EXPECT_EQ(store.GetRun(r[5])->run.status, RunStatus::kRunning);
}

TEST_F(StorageTest, PruneByAgeKeepsWhatAnyLimitKeeps) {
  auto now = std::make_shared<std::chrono::system_clock::time_point>();
  RunStore store(Path("v.db"), SettableClock(now));
  // Runs ended on days 0, 10, 20, 30 (at 2 am); today is day 31.
  const std::vector<RunId> r = RunsEndedOn(store, *now, {0, 10, 20, 30}, 31);

  EXPECT_TRUE(store.Prune({}).runs.empty()) << "no limit: retention is off";
  EXPECT_EQ(store.Prune({.max_age_days = 15, .dry_run = true}).runs,
            (std::vector<RunId>{r[0], r[1]}));
  // Kept by the count (the newest three) or by the age (younger than 15 days): only day 0 goes.
  EXPECT_EQ(store.Prune({.keep_runs = 3, .max_age_days = 15}).runs, (std::vector<RunId>{r[0]}));
  // Exactly at the limit is not older than it: day 10's run ended 21 days minus 2 hours ago.
  EXPECT_TRUE(store.Prune({.max_age_days = 21}).runs.empty());
  EXPECT_EQ(store.Prune({.max_age_days = 20.5}).runs, (std::vector<RunId>{r[1]}));
  EXPECT_EQ(IdsOf(store.ListRuns()), (std::vector<RunId>{r[2], r[3], r[4]}));

  EXPECT_THROW(store.Prune({.keep_runs = -1}), StorageError);
  EXPECT_THROW(store.Prune({.max_age_days = -2}), StorageError);
  EXPECT_THROW(store.Prune({.max_age_days = std::nan("")}), StorageError);
}

TEST_F(StorageTest, PruneWithVacuumShrinksTheFile) {
  const fs::path path = Path("v.db");
  RunStore store(path);
  const GridGeometry geometry(0.05, {0, 0}, {300, 200});
  for (int run = 0; run < 4; ++run) {
    const Fixture f = MakeRunningEpisode(store);
    // Maps that do not compress: the file grows by about 60 KB a snapshot.
    for (int step = 0; step < 4; ++step) {
      store.SaveMapSnapshot(f.episode, step, RandomGrid(run * 10 + step, geometry));
    }
    store.FinishRun(f.run);
  }
  const PruneResult kept = store.Prune({.keep_runs = 1});
  ASSERT_EQ(kept.runs.size(), 3u);
  EXPECT_EQ(kept.file_bytes_after, kept.file_bytes_before) << "freed pages stay in the file";
  const Fixture f = MakeRunningEpisode(store);
  store.SaveMapSnapshot(f.episode, 0, RandomGrid(99, geometry));
  store.FinishRun(f.run);
  const PruneResult vacuumed = store.Prune({.keep_runs = 1, .vacuum = true});
  ASSERT_EQ(vacuumed.runs.size(), 1u);
  EXPECT_LT(vacuumed.file_bytes_after * 4, vacuumed.file_bytes_before);
  store.CheckpointWal();
  EXPECT_EQ(static_cast<int64_t>(fs::file_size(path)), vacuumed.file_bytes_after);
  EXPECT_EQ(store.database().QueryText("PRAGMA integrity_check"), "ok");
  EXPECT_EQ(store.LoadMapSnapshot(f.episode)->grid.data(), RandomGrid(99, geometry).data());
}

TEST_F(StorageTest, AReadOnlyStoreCanOnlyDryRunAPrune) {
  const fs::path path = Path("v.db");
  {
    RunStore store(path);
    store.FinishRun(store.CreateRun({.strategy = "cost", .world = "hall"}));
  }
  RunStore reader(path, {.read_only = true});
  EXPECT_EQ(reader.Prune({.keep_runs = 0, .dry_run = true}).runs.size(), 1u);
  EXPECT_THROW(reader.Prune({.keep_runs = 0}), StorageError);
  EXPECT_EQ(reader.ListRuns().size(), 1u);
}

TEST_F(StorageTest, ACallersTransactionMakesSeveralCallsOneUnit) {
  RunStore store(Path("v.db"));
  const Fixture f = MakeRunningEpisode(store);
  {
    Transaction transaction(store.database());
    store.RecordDecision(DecisionAt(f.episode, 0, 1));
    store.RecordDecision(DecisionAt(f.episode, 1, 1));
    // A failing call undoes only itself (a savepoint) ...
    EXPECT_THROW(store.RecordDecision(DecisionAt(f.episode, 7, 1)), StorageError);
    EXPECT_EQ(store.ListDecisions(f.episode).size(), 2u);
  }  // ... and leaving the scope without Commit() undoes the rest.
  EXPECT_TRUE(store.ListDecisions(f.episode).empty());
  {
    Transaction transaction(store.database());
    store.RecordDecision(DecisionAt(f.episode, 0, 1));
    store.RecordStepMetrics(f.episode, {.step = 1});
    transaction.Commit();
  }
  EXPECT_EQ(store.ListDecisions(f.episode).size(), 1u);
  EXPECT_EQ(store.ListStepMetrics(f.episode).size(), 1u);
}

TEST_F(StorageTest, IntegrityCheckPassesAfterAMixedWorkload) {
  RunStore store(Path("v.db"));
  for (int r = 0; r < 3; ++r) {
    const Fixture f = MakeRunningEpisode(store, r);
    for (int step = 0; step < 50; ++step) {
      const DecisionId id = store.RecordDecision(DecisionAt(f.episode, step % 2, step));
      store.SetDecisionOutcome(id, GoalStatus::kReached, step + 0.5);
      store.RecordStepMetrics(f.episode, {.step = step, .coverage = step / 50.0});
      if (step % 10 == 0) {
        store.SaveMapSnapshot(f.episode, step, RandomGrid(step, GridGeometry(0.05, {}, {64, 64})));
      }
    }
    store.EndEpisode(f.episode, {.status = EpisodeStatus::kSuccess, .steps = 50});
    store.FinishRun(f.run);
  }
  store.SaveCheckpoint({.name = "c", .algo = "a"}, std::vector<uint8_t>(100000, 3));
  store.CheckpointWal();
  EXPECT_EQ(store.database().QueryText("PRAGMA integrity_check"), "ok");
  EXPECT_FALSE(store.database().Prepare("PRAGMA foreign_key_check").Step());
}

TEST(Iso8601Test, FormatsUtcWithMilliseconds) {
  using namespace std::chrono;
  const sys_days day = year{2024} / 2 / 29;
  EXPECT_EQ(FormatIso8601Utc(day + hours(23) + minutes(59) + seconds(58) + milliseconds(7)),
            "2024-02-29T23:59:58.007Z");
  EXPECT_EQ(FormatIso8601Utc(system_clock::time_point{} - milliseconds(1)),
            "1969-12-31T23:59:59.999Z");
}

// --- kill -9 -------------------------------------------------------------------------------

// What the writer child reports through the pipe after each commit. 16 bytes: a pipe write
// of at most PIPE_BUF bytes is atomic, so a report is never torn.
struct CommitReport {
  int64_t decision_id;
  int64_t step;
};

// The child: writes decisions (and metrics, outcomes, snapshots) as a server would, reporting
// each committed decision, until it is killed. Never returns.
[[noreturn]] void WriteUntilKilled(const fs::path& path, EpisodeId episode, int report_fd) {
  try {
    RunStore store(path);
    const OccupancyGrid map = RandomGrid(5, GridGeometry(0.05, {}, {160, 120}));
    for (int step = 0; step < 1000000; ++step) {
      const DecisionId id = store.RecordDecision(DecisionAt(episode, step % 2, step));
      const CommitReport report{id.value, step};
      if (write(report_fd, &report, sizeof report) != sizeof report) _exit(3);
      store.SetDecisionOutcome(id, GoalStatus::kReached, step + 0.25);
      store.RecordStepMetrics(episode, {.step = step,
                                        .stamp_s = 0.5 * step,
                                        .coverage = 0.001 * step,
                                        .explored_m2 = static_cast<double>(step)});
      if (step % 7 == 0) store.SaveMapSnapshot(episode, step, map);
    }
  } catch (...) {
    _exit(2);
  }
  _exit(0);
}

TEST_F(StorageTest, SurvivesKillNineAtRandomMoments) {
  const fs::path path = Path("crash.db");
  std::mt19937 random(20250101);
  std::vector<std::pair<EpisodeId, CommitReport>> committed;
  constexpr int kTrials = 8;
  for (int trial = 0; trial < kTrials; ++trial) {
    EpisodeId episode;
    {
      RunStore store(path);
      store.MarkInterrupted();
      episode = MakeRunningEpisode(store, trial).episode;
    }
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      close(fds[0]);
      WriteUntilKilled(path, episode, fds[1]);
    }
    close(fds[1]);

    // Let it commit a seeded number of decisions, then kill it a seeded time later, most
    // likely in the middle of a write.
    const int reports_before_kill = std::uniform_int_distribution<int>(1, 150)(random);
    const int delay_us = std::uniform_int_distribution<int>(0, 3000)(random);
    int received = 0;
    CommitReport report{};
    while (received < reports_before_kill &&
           read(fds[0], &report, sizeof report) == sizeof report) {
      committed.emplace_back(episode, report);
      ++received;
    }
    ASSERT_EQ(received, reports_before_kill) << "the writer stopped early";
    usleep(delay_us);
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "the writer exited by itself with status " << status;
    // Reports written before the kill are committed too.
    while (read(fds[0], &report, sizeof report) == sizeof report) {
      committed.emplace_back(episode, report);
    }
    close(fds[0]);

    RunStore store(path);
    ASSERT_EQ(store.database().QueryText("PRAGMA integrity_check"), "ok") << "trial " << trial;
    EXPECT_FALSE(store.database().Prepare("PRAGMA foreign_key_check").Step());
    std::set<EpisodeId> episodes;
    for (const auto& [e, r] : committed) episodes.insert(e);
    std::map<int64_t, StoredDecision> by_id;
    for (EpisodeId e : episodes) {
      for (StoredDecision& d : store.ListDecisions(e)) by_id.emplace(d.id.value, std::move(d));
    }
    for (const auto& [e, r] : committed) {
      const auto it = by_id.find(r.decision_id);
      ASSERT_NE(it, by_id.end()) << "committed decision " << r.decision_id << " is lost";
      const int step = static_cast<int>(r.step);
      EXPECT_EQ(it->second.episode, e);
      EXPECT_EQ(it->second.step, step);
      EXPECT_EQ(it->second.pose, DecisionAt(e, step % 2, step).pose);
    }
    EXPECT_EQ(store.GetEpisode(episode)->status, EpisodeStatus::kRunning);
    const InterruptedCounts counts = store.MarkInterrupted();
    EXPECT_EQ(counts.episodes, 1);
    EXPECT_EQ(counts.runs, 1);
    EXPECT_EQ(store.GetEpisode(episode)->status, EpisodeStatus::kInterrupted);
  }
  EXPECT_GE(committed.size(), static_cast<size_t>(kTrials));
}

}  // namespace
}  // namespace vorex
