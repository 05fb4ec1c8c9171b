#pragma once
// The numbered schema migrations of the SQLite store (storage/migrations/NNNN_name.sql,
// embedded into the library at build time). Migration N takes a database from
// PRAGMA user_version N-1 to N; each runs in its own transaction.

#include <span>
#include <string_view>

namespace magcal::storage {

struct Migration {
  int version;            ///< the user_version after it ran (1, 2, ...)
  std::string_view name;  ///< file name without extension, e.g. "0001_initial"
  std::string_view sql;
};

/// All migrations, in order; element i has version i + 1.
std::span<const Migration> Migrations();

/// The schema version this binary writes and expects (the number of migrations).
int LatestSchemaVersion();

}  // namespace magcal::storage
