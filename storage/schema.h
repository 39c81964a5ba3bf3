#pragma once
// The vorex database schema and its migrations. The schema version is the file's
// `PRAGMA user_version`; its `PRAGMA application_id` marks it as a vorex database. The tables
// are documented for users of the sqlite3 shell in storage/SCHEMA.md.

#include <cstdint>
#include <span>
#include <string_view>

#include "storage/sqlite.h"

namespace vorex {

// "VORX" in ASCII: `PRAGMA application_id` of every vorex database.
inline constexpr int32_t kVorexApplicationId = 0x564F5258;

// One step of the schema: the SQL that turns version "version - 1" into "version".
struct Migration {
  int version = 0;  // 1, 2, 3 ... without gaps
  std::string_view sql;
};

// Every migration this build knows, in order.
std::span<const Migration> VorexMigrations();
// The schema version this build writes: VorexMigrations().back().version.
int LatestSchemaVersion();

// Makes "db" ready for the vorex API:
//  - refuses (StorageError naming the file, file untouched) a database whose user_version is
//    newer than the last of "migrations", a SQLite database that has tables but no vorex
//    schema, or one whose application_id is not kVorexApplicationId;
//  - switches the file to WAL journal mode;
//  - applies the missing migrations, each in its own transaction together with its
//    user_version bump, so a failing migration leaves the file at the previous version.
//    Migrations run with foreign key enforcement off (so that one may rebuild a referenced
//    table), and one that leaves a dangling foreign key (PRAGMA foreign_key_check) fails.
// Safe against several processes opening a new file at once. A read-only "db" is only checked,
// and must already be at the latest version.
void EnsureSchema(Database& db, std::span<const Migration> migrations = VorexMigrations());

}  // namespace vorex
