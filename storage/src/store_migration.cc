// MigrateSqliteToPostgres: copy an SQLite store's rows into an empty PostgreSQL store in one
// transaction, verify every row read back, then commit (store_migration.h).

#include "magcal/storage/store_migration.h"

#include <algorithm>

#include "magcal/common/digest.h"
#include "postgres_store_internal.h"
#include "raw_codec.h"
#include "store_dump.h"

namespace magcal::storage {
namespace {

using dump::ApiKeyRow;
using dump::CalibrationRow;
using dump::IdempotencyRow;
using dump::RawRow;
using dump::SensorRow;

[[noreturn]] void Mismatch(const std::string& what) {
  throw Error(ErrorKind::kInternal,
              "verification failed: " + what +
                  "; the transaction was rolled back and the target is unchanged");
}

void RefuseNonEmpty(dump::PostgresDumpTarget& target, const std::string& where) {
  const std::array<std::int64_t, 5> n = target.CountRows();
  if (n[0] == 0 && n[1] == 0 && n[2] == 0 && n[3] == 0 && n[4] == 0) return;
  throw Error(ErrorKind::kConflict,
              "the target " + where + " is not empty: it holds " + std::to_string(n[1]) +
                  " calibrations, " + std::to_string(n[4]) + " API keys and " +
                  std::to_string(n[0]) +
                  " sensors; migrate-store copies only into a database without calibrations "
                  "and keys (start no replica and import no key file before it). Nothing was "
                  "changed");
}

StoreMigrationSummary Copy(dump::SqliteDumpSource& source, dump::PostgresDumpTarget& target) {
  StoreMigrationSummary s;
  // Sensors first (calibrations reference them), their current sets last (those reference
  // calibrations).
  source.ForEachSensor([&](const SensorRow& row) {
    target.InsertSensor(row);
    ++s.sensors;
  });
  std::int64_t max_seq = 0;
  source.ForEachCalibration([&](const CalibrationRow& row, const RawRow& raw) {
    target.InsertCalibration(row, raw);
    ++s.calibrations;
    ++s.raw_sample_sets;
    ++(row.status() == "accepted" ? s.accepted : s.rejected);
    max_seq = std::max(max_seq, row.seq);
  });
  target.ContinueSeqAfter(max_seq);
  source.ForEachSensor([&](const SensorRow& row) { target.SetCurrent(row); });
  source.ForEachIdempotency([&](const IdempotencyRow& row) {
    target.InsertIdempotency(row);
    ++s.idempotency_records;
  });
  source.ForEachApiKey([&](const ApiKeyRow& row) {
    target.InsertApiKey(row);
    ++s.api_keys;
    if (row.revoked_us) ++s.revoked_api_keys;
  });
  return s;
}

void VerifyCalibration(dump::PostgresDumpTarget& target, const CalibrationRow& row,
                       const RawRow& raw) {
  const std::string name = "calibration " + row.id();
  const auto got = target.FindCalibration(row.seq);
  if (!got) Mismatch(name + " is missing from the target");
  if (Sha256Hex(got->document()) != Sha256Hex(row.document())) {
    Mismatch(name + ": the SHA-256 of its stored document differs from the source's");
  }
  if (!(*got == row)) Mismatch(name + ": a stored field differs from the source's");
  const auto got_raw = target.FindRaw(row.seq);
  if (!got_raw) Mismatch("the raw samples of " + name + " are missing from the target");
  if (!(*got_raw == raw)) Mismatch("the raw samples of " + name + " differ from the source's");
  // The bytes as received, restored from the target, must have the source's SHA-256.
  try {
    (void)DecodeRaw(got_raw->codec, got_raw->data, static_cast<std::size_t>(got_raw->size_bytes),
                    raw.sha256, row.id());
  } catch (const std::exception& e) {
    Mismatch("the raw samples of " + name + " read back from the target: " + e.what());
  }
}

void Verify(dump::SqliteDumpSource& source, dump::PostgresDumpTarget& target,
            const StoreMigrationSummary& s) {
  source.ForEachSensor([&](const SensorRow& row) {
    const auto got = target.FindSensor(row.serial);
    if (!got || !(*got == row)) Mismatch("sensor " + row.serial + " differs from the source's");
  });
  source.ForEachCalibration(
      [&](const CalibrationRow& row, const RawRow& raw) { VerifyCalibration(target, row, raw); });
  source.ForEachIdempotency([&](const IdempotencyRow& row) {
    const auto got = target.FindIdempotency(row.scope, row.key);
    if (!got || !(*got == row)) {
      Mismatch("the idempotency record (" + row.scope + ", " + row.key +
               ") differs from the source's");
    }
  });
  source.ForEachApiKey([&](const ApiKeyRow& row) {
    const auto got = target.FindApiKey(row.id);
    if (!got || !(*got == row)) Mismatch("API key " + row.id + " differs from the source's");
  });
  const std::array<std::int64_t, 5> want = {s.sensors, s.calibrations, s.raw_sample_sets,
                                            s.idempotency_records, s.api_keys};
  if (target.CountRows() != want) {
    Mismatch("the target holds other numbers of rows than were copied");
  }
}

}  // namespace

StoreMigrationSummary MigrateSqliteToPostgres(const std::string& sqlite_path,
                                              const PostgresStoreOptions& target) {
  std::string why;
  if (!target.IsValid(&why)) throw Error(ErrorKind::kInvalidArgument, why);
  const std::string where = RedactPostgresConninfo(target.conninfo);
  dump::SqliteDumpSource source(sqlite_path);  // refuses a source that is not one first
  if (const auto n = source.CountProductRows(); n[0] > 0 || n[1] > 0) {
    throw Error(ErrorKind::kConflict,
                "the source holds " + std::to_string(n[0]) + " installations and " +
                    std::to_string(n[1]) +
                    " acceptance checks (docs/spec/api.md §11), which migrate-store does not "
                    "copy yet; nothing was changed");
  }
  // Brings the target to this binary's schema (or refuses a newer one), as a replica would.
  PostgresStore::Open(target).reset();

  pg::Connection c(pg::ConnectSettings{target.conninfo, target.connect_timeout_s,
                                       target.statement_timeout_ms, "magcal-migrate-store"});
  pg::Transaction tx(c);
  // The lock every write of every replica takes (postgres_store.h): they wait for the import.
  c.Exec("SELECT pg_advisory_xact_lock($1)", pg::Params().Int(kWriteLockKey),
         "waiting for the store's write lock");
  dump::PostgresDumpTarget out(c);
  RefuseNonEmpty(out, where);
  const StoreMigrationSummary summary = Copy(source, out);
  Verify(source, out, summary);
  tx.Commit();
  return summary;
}

std::string FormatStoreMigrationSummary(const StoreMigrationSummary& s) {
  return std::to_string(s.calibrations) + " calibrations (" + std::to_string(s.accepted) +
         " accepted = parameter-set versions, " + std::to_string(s.rejected) + " rejected), " +
         std::to_string(s.raw_sample_sets) + " raw sample sets, " + std::to_string(s.sensors) +
         " sensors, " + std::to_string(s.idempotency_records) + " idempotency records, " +
         std::to_string(s.api_keys) + " API keys (" + std::to_string(s.revoked_api_keys) +
         " revoked)";
}

}  // namespace magcal::storage
