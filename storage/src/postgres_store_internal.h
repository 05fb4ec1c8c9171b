#pragma once
// PostgresStore's private helpers shared by postgres_store.cc, postgres_calibrations.cc and
// postgres_api_keys.cc: the advisory lock keys and the read/write templates.

#include <cstdint>

#include "magcal/storage/postgres_store.h"
#include "postgres_connection.h"
#include "postgres_pool.h"

namespace magcal::storage {

/// Id, time and (when `versioned`) the next version of `serial`'s one sequence (calibrations
/// and thermal sets), read under the write lock. created_at strictly increases in commit order
/// even if a clock steps back or replicas' clocks disagree.
store::Assigned AssignNext(pg::Connection& w, std::string_view serial, bool versioned);

/// Advisory lock keys ("magcal" in ASCII, then a number), scoped to the database.
inline constexpr std::int64_t kMigrationLockKey = 0x6d616763616c0001;
inline constexpr std::int64_t kWriteLockKey = 0x6d616763616c0002;

template <typename T>
T PostgresStore::Read(const std::function<T(pg::Connection&)>& read) {
  for (int attempt = 0;; ++attempt) {
    pg::Pool::Lease lease = pool_->Acquire();
    try {
      return read(*lease);
    } catch (const store::StorageError&) {
      // A pooled connection the server dropped since its last use (a restart, a failover)
      // fails on first use: one retry on a new connection. Reads change nothing, so it is safe.
      if (attempt == 0 && lease.reused() && !lease->Usable()) continue;
      throw;
    }
  }
}

template <typename T>
T PostgresStore::Write(const std::function<T(pg::Connection&)>& write) {
  for (int attempt = 0;; ++attempt) {
    pg::Pool::Lease lease = pool_->Acquire();
    std::optional<pg::Transaction> tx;
    try {
      tx.emplace(*lease);
    } catch (const store::StorageError&) {
      // Nothing was written yet: a stale pooled connection may be replaced once.
      if (attempt == 0 && lease.reused() && !lease->Usable()) continue;
      throw;
    }
    // Every write of every process holds this lock until its commit (see postgres_store.h).
    lease->Exec("SELECT pg_advisory_xact_lock($1)", pg::Params().Int(kWriteLockKey),
                "waiting for the store's write lock");
    T result = write(*lease);
    tx->Commit();
    return result;
  }
}

}  // namespace magcal::storage
