#pragma once
// A small RAII layer over the SQLite3 C API: a connection (Database), a prepared statement
// (Statement) and a transaction (Transaction). Every SQLite failure becomes a StorageError that
// carries SQLite's message, its extended result code and what was being done (the SQL or the
// file). Nothing here knows the vorex schema; that is storage/schema.h.
//
// Not thread-safe: a Database and its Statements are used from one thread at a time.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace vorex {

// A failure of the storage layer: SQLite reported an error, the file is not a (vorex) database,
// or a stored value is malformed. what() names the file or the SQL involved.
class StorageError : public std::runtime_error {
 public:
  // "sqlite_code" is SQLite's extended result code, or 0 when the error is vorex's own.
  explicit StorageError(const std::string& message, int sqlite_code = 0)
      : std::runtime_error(message), sqlite_code_(sqlite_code) {}
  int sqlite_code() const { return sqlite_code_; }

 private:
  int sqlite_code_;
};

class Statement;

struct DatabaseOptions {
  // Open read-only: never creates the file, never writes to it (a WAL database still needs its
  // "-shm" file, so its directory must be writable or the file already checkpointed).
  bool read_only = false;
  // How long a statement waits for another connection's lock before it fails with
  // SQLITE_BUSY [ms].
  int busy_timeout_ms = 5000;
  // synchronous=FULL instead of NORMAL (see Durability below): every commit is fsync'ed before
  // it returns, so it survives a power loss or kernel crash too.
  bool synchronous_full = false;
};

// One connection to one database file. Opening sets, for this connection only:
// foreign_keys=ON, busy_timeout, synchronous=NORMAL, extended result codes. It never writes to
// the file: the journal mode and the schema are storage/schema.h's business, so that a file
// that turns out to be foreign or too new can be refused untouched.
//
// Durability (synchronous=NORMAL): in WAL mode a commit is written to the WAL before the call
// returns but not fsync'ed; the WAL is synced at checkpoints. A committed transaction therefore
// survives a crash or kill -9 of the process (the data is in the OS page cache and the WAL is
// replayed on the next open), and the database is never corrupted, but the last transactions
// before a power loss or kernel crash may be rolled back. synchronous=FULL
// (DatabaseOptions::synchronous_full; vorexd's default) closes that window at the cost of one
// fsync per commit.
class Database {
 public:
  // Opens (and, unless read-only, creates) "path". Throws StorageError naming "path" when it
  // cannot be opened, is a directory, or has a non-empty header that is not SQLite's.
  explicit Database(const std::filesystem::path& path, DatabaseOptions options = {});
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  // Closes the connection; unfinished statements must be destroyed first.
  ~Database();

  // Runs "sql" (one or more statements, no parameters, results discarded).
  void Execute(std::string_view sql);
  Statement Prepare(std::string_view sql);
  // Runs a one-row, one-column query (e.g. a PRAGMA) and returns its value as text; nullopt
  // when the query returns no row or NULL.
  std::optional<std::string> QueryText(std::string_view sql);
  // Runs a one-row, one-column query whose value is an integer.
  int64_t QueryInt(std::string_view sql);

  int64_t LastInsertRowId() const;
  // Rows changed by the most recent INSERT, UPDATE or DELETE.
  int64_t Changes() const;
  // True while a transaction is open on this connection.
  bool InTransaction() const;
  bool read_only() const { return options_.read_only; }
  const std::filesystem::path& path() const { return path_; }
  sqlite3* handle() const { return db_; }

  // Throws a StorageError for "code" with SQLite's current message and "context".
  [[noreturn]] void Fail(int code, std::string_view context) const;

 private:
  void Close() noexcept;

  sqlite3* db_ = nullptr;
  std::filesystem::path path_;
  DatabaseOptions options_;
};

// A prepared statement. Parameters are numbered from 1 as in SQLite ("?1", "?2" ...); columns
// from 0. Bound text and blobs are copied, so the arguments need not outlive the call.
class Statement {
 public:
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  Statement& BindInt(int index, int64_t value);
  Statement& BindDouble(int index, double value);
  Statement& BindText(int index, std::string_view value);
  // A zero-length span binds an empty blob, not NULL.
  Statement& BindBlob(int index, std::span<const uint8_t> value);
  Statement& BindNull(int index);
  Statement& BindOptionalInt(int index, std::optional<int64_t> value);
  Statement& BindOptionalDouble(int index, std::optional<double> value);
  Statement& BindOptionalText(int index, const std::optional<std::string>& value);

  // Advances: true when a row is ready to read, false when the statement is done. Throws
  // StorageError (with the SQL) on any error, e.g. a constraint violation.
  bool Step();
  // Steps a statement that returns no rows (INSERT, UPDATE ...) to completion.
  void Run();
  // Makes the statement ready to run again; bindings are kept until rebound or cleared.
  void Reset();
  void ClearBindings();

  bool IsNull(int column) const;
  int64_t ColumnInt(int column) const;
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  std::vector<uint8_t> ColumnBlob(int column) const;
  std::optional<int64_t> ColumnOptionalInt(int column) const;
  std::optional<double> ColumnOptionalDouble(int column) const;
  std::optional<std::string> ColumnOptionalText(int column) const;

  std::string_view sql() const { return sql_; }

 private:
  friend class Database;
  Statement(const Database* db, sqlite3_stmt* stmt, std::string sql)
      : db_(db), stmt_(stmt), sql_(std::move(sql)) {}
  void Check(int code, std::string_view what) const;

  const Database* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

// A transaction that rolls back on scope exit unless Commit() was called. The outermost one is
// BEGIN IMMEDIATE (it takes the write lock at once, so it never fails half-way on a lock
// upgrade); one opened while another is active on the same connection is a SAVEPOINT, so an
// inner rollback undoes only the inner work.
class Transaction {
 public:
  explicit Transaction(Database& db);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  // Rolls back when neither Commit() nor Rollback() ran; never throws.
  ~Transaction();

  // Makes the work durable (outermost) or folds it into the enclosing transaction (nested).
  // Throws StorageError on failure; the transaction is then rolled back.
  void Commit();
  void Rollback();
  bool nested() const { return !savepoint_.empty(); }

 private:
  void RollbackNoThrow() noexcept;

  Database& db_;
  std::string savepoint_;  // empty for the outermost transaction
  bool open_ = true;
};

}  // namespace vorex
