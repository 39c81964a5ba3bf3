#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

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

}  // namespace
}  // namespace vorex
