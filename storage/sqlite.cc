#include "storage/sqlite.h"

#include <sqlite3.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <utility>

namespace vorex {
namespace {

// The first 16 bytes of every SQLite 3 database file (https://sqlite.org/fileformat.html).
constexpr std::string_view kSqliteHeader("SQLite format 3\0", 16);

std::string Quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

// Refuses, before SQLite touches it, a file that exists, is not empty and does not start with
// the SQLite header. An empty or missing file is fine: SQLite treats it as a new database.
void CheckHeader(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return;
  if (std::filesystem::is_directory(status)) {
    throw StorageError("cannot open database " + Quoted(path) + ": it is a directory");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size == 0) return;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StorageError("cannot open database " + Quoted(path) + ": cannot read it");
  std::array<char, 16> header{};
  in.read(header.data(), header.size());
  if (in.gcount() != static_cast<std::streamsize>(header.size()) ||
      std::string_view(header.data(), header.size()) != kSqliteHeader) {
    throw StorageError(Quoted(path) +
                       " is not a SQLite database (its header is not \"SQLite format 3\"); "
                       "refusing to open it, the file was not modified");
  }
}

}  // namespace

Database::Database(const std::filesystem::path& path, DatabaseOptions options)
    : path_(path), options_(options) {
  CheckHeader(path);
  const int flags =
      (options.read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE) |
      SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    // sqlite3_open_v2 returns a handle (for the message) even on failure, unless out of memory.
    std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    Close();
    throw StorageError("cannot open database " + Quoted(path) + ": " + message, rc);
  }
  sqlite3_extended_result_codes(db_, 1);
  try {
    const int busy = sqlite3_busy_timeout(db_, options.busy_timeout_ms);
    if (busy != SQLITE_OK) Fail(busy, "setting busy_timeout on " + Quoted(path));
    // Connection settings only; none of them writes to the file.
    Execute(options.synchronous_full ? "PRAGMA foreign_keys = ON; PRAGMA synchronous = FULL;"
                                     : "PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL;");
    if (QueryInt("PRAGMA foreign_keys") != 1) {
      throw StorageError("SQLite was built without foreign key support; cannot use " +
                         Quoted(path));
    }
  } catch (...) {
    Close();
    throw;
  }
}

Database::Database(Database&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)),
      path_(std::move(other.path_)),
      options_(other.options_) {}

Database& Database::operator=(Database&& other) noexcept {
  if (this != &other) {
    Close();
    db_ = std::exchange(other.db_, nullptr);
    path_ = std::move(other.path_);
    options_ = other.options_;
  }
  return *this;
}

Database::~Database() { Close(); }

void Database::Close() noexcept {
  if (db_ == nullptr) return;
  // sqlite3_close_v2 defers the close until every statement is finalized, so a stray
  // Statement cannot make this leak or fail.
  sqlite3_close_v2(db_);
  db_ = nullptr;
}

void Database::Fail(int code, std::string_view context) const {
  std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(code);
  // SQLite's own message for a foreign file is terse; name the file and say what it means.
  if ((code & 0xff) == SQLITE_NOTADB) {
    message = Quoted(path_) + " is not a SQLite database or is corrupt (" + message + ")";
  } else if ((code & 0xff) == SQLITE_CORRUPT) {
    message = "database " + Quoted(path_) + " is corrupt (" + message + ")";
  }
  throw StorageError(message + " [" + std::string(context) + "]", code);
}

void Database::Execute(std::string_view sql) {
  const std::string text(sql);
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &error);
  sqlite3_free(error);  // sqlite3_errmsg() still holds the same message
  if (rc != SQLITE_OK) Fail(rc, text);
}

Statement Database::Prepare(std::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt);
    Fail(rc, sql);
  }
  if (stmt == nullptr) throw StorageError("no SQL statement in [" + std::string(sql) + "]");
  return Statement(this, stmt, std::string(sql));
}

std::optional<std::string> Database::QueryText(std::string_view sql) {
  Statement statement = Prepare(sql);
  if (!statement.Step()) return std::nullopt;
  return statement.ColumnOptionalText(0);
}

int64_t Database::QueryInt(std::string_view sql) {
  Statement statement = Prepare(sql);
  if (!statement.Step() || statement.IsNull(0)) {
    throw StorageError("expected one integer from [" + std::string(sql) + "]");
  }
  return statement.ColumnInt(0);
}

int64_t Database::LastInsertRowId() const { return sqlite3_last_insert_rowid(db_); }
int64_t Database::Changes() const { return sqlite3_changes64(db_); }
bool Database::InTransaction() const { return sqlite3_get_autocommit(db_) == 0; }

Statement::Statement(Statement&& other) noexcept
    : db_(other.db_), stmt_(std::exchange(other.stmt_, nullptr)), sql_(std::move(other.sql_)) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(stmt_);
    db_ = other.db_;
    stmt_ = std::exchange(other.stmt_, nullptr);
    sql_ = std::move(other.sql_);
  }
  return *this;
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

void Statement::Check(int code, std::string_view what) const {
  if (code != SQLITE_OK) db_->Fail(code, std::string(what) + " in " + sql_);
}

Statement& Statement::BindInt(int index, int64_t value) {
  Check(sqlite3_bind_int64(stmt_, index, value), "binding ?" + std::to_string(index));
  return *this;
}

Statement& Statement::BindDouble(int index, double value) {
  Check(sqlite3_bind_double(stmt_, index, value), "binding ?" + std::to_string(index));
  return *this;
}

Statement& Statement::BindText(int index, std::string_view value) {
  Check(
      sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT, SQLITE_UTF8),
      "binding ?" + std::to_string(index));
  return *this;
}

Statement& Statement::BindBlob(int index, std::span<const uint8_t> value) {
  // A null pointer would bind NULL; an empty blob needs a valid one.
  static constexpr uint8_t kEmpty = 0;
  const void* data = value.empty() ? &kEmpty : value.data();
  Check(sqlite3_bind_blob64(stmt_, index, data, value.size(), SQLITE_TRANSIENT),
        "binding ?" + std::to_string(index));
  return *this;
}

Statement& Statement::BindNull(int index) {
  Check(sqlite3_bind_null(stmt_, index), "binding ?" + std::to_string(index));
  return *this;
}

Statement& Statement::BindOptionalInt(int index, std::optional<int64_t> value) {
  return value ? BindInt(index, *value) : BindNull(index);
}

Statement& Statement::BindOptionalDouble(int index, std::optional<double> value) {
  return value ? BindDouble(index, *value) : BindNull(index);
}

Statement& Statement::BindOptionalText(int index, const std::optional<std::string>& value) {
  return value ? BindText(index, *value) : BindNull(index);
}

bool Statement::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  db_->Fail(rc, sql_);
}

void Statement::Run() {
  while (Step()) {
  }
}

void Statement::Reset() { sqlite3_reset(stmt_); }
void Statement::ClearBindings() { sqlite3_clear_bindings(stmt_); }

bool Statement::IsNull(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

int64_t Statement::ColumnInt(int column) const { return sqlite3_column_int64(stmt_, column); }

double Statement::ColumnDouble(int column) const { return sqlite3_column_double(stmt_, column); }

std::string Statement::ColumnText(int column) const {
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
  const int size = sqlite3_column_bytes(stmt_, column);
  return text != nullptr ? std::string(text, static_cast<size_t>(size)) : std::string();
}

std::vector<uint8_t> Statement::ColumnBlob(int column) const {
  const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(stmt_, column));
  const int size = sqlite3_column_bytes(stmt_, column);
  if (data == nullptr || size <= 0) return {};
  return std::vector<uint8_t>(data, data + size);
}

std::optional<int64_t> Statement::ColumnOptionalInt(int column) const {
  if (IsNull(column)) return std::nullopt;
  return ColumnInt(column);
}

std::optional<double> Statement::ColumnOptionalDouble(int column) const {
  if (IsNull(column)) return std::nullopt;
  return ColumnDouble(column);
}

std::optional<std::string> Statement::ColumnOptionalText(int column) const {
  if (IsNull(column)) return std::nullopt;
  return ColumnText(column);
}

Transaction::Transaction(Database& db) : db_(db) {
  if (db_.InTransaction()) {
    std::array<char, 32> name{};
    std::snprintf(name.data(), name.size(), "vorex_sp_%p", static_cast<void*>(this));
    savepoint_ = name.data();
    db_.Execute("SAVEPOINT " + savepoint_);
  } else {
    db_.Execute("BEGIN IMMEDIATE");
  }
}

Transaction::~Transaction() {
  if (open_) RollbackNoThrow();
}

void Transaction::Commit() {
  if (!open_) throw StorageError("Commit() on a transaction that is already closed");
  try {
    db_.Execute(nested() ? "RELEASE " + savepoint_ : std::string("COMMIT"));
  } catch (...) {
    RollbackNoThrow();
    throw;
  }
  open_ = false;
}

void Transaction::Rollback() {
  if (!open_) return;
  open_ = false;
  if (nested()) {
    db_.Execute("ROLLBACK TO " + savepoint_ + "; RELEASE " + savepoint_);
  } else if (db_.InTransaction()) {
    db_.Execute("ROLLBACK");
  }
}

void Transaction::RollbackNoThrow() noexcept {
  try {
    Rollback();
  } catch (...) {
    // Some errors (SQLITE_FULL, SQLITE_IOERR, ...) roll the transaction back by themselves;
    // there is nothing left to undo and no one to tell from a destructor.
  }
  open_ = false;
}

}  // namespace vorex
