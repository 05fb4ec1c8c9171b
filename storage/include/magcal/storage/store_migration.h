#pragma once
// `magcal-server migrate-store`: moves a service from its SQLite file to PostgreSQL by copying
// the stored rows (not the Store interface's view of them): calibrations with their ids,
// sequence numbers, versions, stored times and documents; raw samples as stored; sensors and
// their current parameter sets; idempotency records; API keys with their salted hashes,
// revocation times and stations; the stations' check standards, runs (with their series
// ordinals) and events; thermal parameter sets with their plateau lists. Clients see the same resources, ETags and page tokens afterwards, the same
// tokens authenticate, and an idempotent retry gets its first answer.
//
//  - The source is read in one SQLite read transaction (one snapshot); it is never written.
//  - The target must be empty (no calibration, no API key); it is migrated to this binary's
//    schema first. The whole import is ONE PostgreSQL transaction holding the store's write
//    lock (postgres_store.h), so replicas already running wait and nothing is half-copied.
//  - Before the commit every row is read back from the target and compared with the source,
//    field by field; the documents and raw samples also by SHA-256. Any difference rolls the
//    transaction back.
//  - Memory: one calibration (with its raw samples) at a time, from each side.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "magcal/storage/postgres_store.h"

namespace magcal::storage {

/// What was copied (and verified).
struct StoreMigrationSummary {
  std::int64_t sensors = 0;
  std::int64_t calibrations = 0;
  std::int64_t accepted = 0;  ///< = parameter-set versions
  std::int64_t rejected = 0;
  std::int64_t raw_sample_sets = 0;
  std::int64_t idempotency_records = 0;
  std::int64_t api_keys = 0;
  std::int64_t revoked_api_keys = 0;
  /// Rows of each table copied as it is (storage/src/plain_tables.h: the station tables, the
  /// thermal sets), by table name, in the order copied.
  std::vector<std::pair<std::string, std::int64_t>> plain_rows;
};

/// Copies the SQLite database `sqlite_path` into the empty PostgreSQL database of `target`.
/// Throws magcal::Error: kInvalidArgument if the source is not a magcal SQLite database at
/// this binary's schema version; kConflict if the target is not empty; kInternal if a row
/// read back differs (naming it); store::StorageError if a database fails. Messages never
/// contain the target's password. Nothing is committed unless everything was verified.
StoreMigrationSummary MigrateSqliteToPostgres(const std::string& sqlite_path,
                                              const PostgresStoreOptions& target);

/// One line: "N calibrations (A accepted, R rejected), …".
std::string FormatStoreMigrationSummary(const StoreMigrationSummary& summary);

}  // namespace magcal::storage
