#pragma once
// The numbered schema migrations of the stores, embedded into the library at build time.
// SQLite (storage/migrations/NNNN_name.sql): migration N takes a database from PRAGMA
// user_version N-1 to N. PostgreSQL (storage/migrations/postgresql/NNNN_name.sql): migration
// N is recorded as row N of the table magcal_schema_version. Each runs in its own transaction.

#include <span>
#include <string_view>

namespace magcal::storage {

struct Migration {
  int version;            ///< the schema version after it ran (1, 2, ...)
  std::string_view name;  ///< file name without extension, e.g. "0001_initial"
  std::string_view sql;
};

/// All migrations, in order; element i has version i + 1.
std::span<const Migration> Migrations();

/// The schema version this binary writes and expects (the number of migrations).
int LatestSchemaVersion();

/// The PostgreSQL store's migrations, in order; element i has version i + 1.
std::span<const Migration> PostgresMigrations();

/// The PostgreSQL schema version this binary writes and expects.
int PostgresLatestSchemaVersion();

}  // namespace magcal::storage
