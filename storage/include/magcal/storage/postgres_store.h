#pragma once
// The PostgreSQL implementation of magcal::store::Store (libpq), for several server
// replicas sharing one database.
//
// Semantics are the SQLite store's (sqlite_store.h), operation by operation:
//  - Every write transaction first takes one transaction-scoped advisory lock
//    (pg_advisory_xact_lock, one key per database), so writes of all processes commit one
//    at a time: a version is max(version) + 1 of its serial and a stored time is later than
//    the last one stored, both read under the lock, so versions are gapless and stored times
//    strictly increase in commit order across replicas. Reads take no lock: each is one
//    statement, which sees one consistent snapshot.
//  - Calibrations and raw samples are immutable: triggers refuse UPDATE, DELETE and TRUNCATE
//    (storage/migrations/postgresql/0001_initial.sql).
//  - Raw samples, page tokens, API key hashes and argument checks are shared with SQLite.
//  - Migrations (storage/migrations/postgresql/) run on Open under pg_advisory_lock, each in
//    its own transaction, recorded in magcal_schema_version; a newer schema is refused.
//
// Connections: a bounded pool (pg::Pool), opened on demand, one per concurrent call; a
// call waits at most `acquire_timeout_ms` for one. Every session has statement_timeout and
// synchronous_commit = on (a commit is durable when AddCalibration returns); connecting is
// bounded by connect_timeout. A broken connection is dropped and the next call reconnects;
// a read that fails on a stale pooled connection is retried once on a fresh one. Backup is
// not offered: use pg_dump. The connection string may contain a password (or it comes from
// PGPASSWORD / PGPASSFILE); no message or log line of this store ever contains it.

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "magcal/store/store.h"

namespace magcal::storage {

namespace pg {
class Pool;
class Connection;
}  // namespace pg

struct PostgresStoreOptions {
  /// A libpq connection URI ("postgresql://user@host:5432/magcal") or key=value string
  /// ("host=db dbname=magcal user=magcal").
  std::string conninfo;
  /// Connections open at most at once (concurrent calls beyond it wait); 1 … 256.
  int pool_size = 8;
  /// How long a call waits for a free connection before StorageError (kUnavailable).
  int acquire_timeout_ms = 5000;
  /// libpq connect_timeout, seconds (2 … 600; libpq treats 1 as 2).
  int connect_timeout_s = 5;
  /// Server-side statement_timeout of every session, milliseconds (≥ 100). It also bounds
  /// the wait for the write lock.
  int statement_timeout_ms = 30000;

  /// True when the options can be used; else `*why` (if given) says what is wrong.
  [[nodiscard]] bool IsValid(std::string* why) const;
};

/// True if `target` names a PostgreSQL database rather than an SQLite file: a libpq URI
/// (postgresql:// or postgres://) or a key=value string with '=' and "dbname" or "host".
bool IsPostgresConninfo(const std::string& target);

/// `conninfo` without its password, for logs and messages ("host=… port=… dbname=… user=…").
std::string RedactPostgresConninfo(const std::string& conninfo);

class PostgresStore final : public store::Store {
 public:
  /// Connects, migrates, and keeps the pool. Throws store::StorageError (kUnavailable) if
  /// the database cannot be reached or has a newer schema; magcal::Error(kInvalidArgument)
  /// for invalid options or an unparsable connection string.
  static std::unique_ptr<PostgresStore> Open(const PostgresStoreOptions& options);
  ~PostgresStore() override;

  [[nodiscard]] std::optional<store::EncodedSamples> EncodeSamples(
      std::string_view bytes, std::string_view content_encoding,
      const std::optional<std::string>& sha256_hex) const override;
  store::AddCalibrationResult AddCalibration(
      const store::NewCalibration& calibration, const store::CalibrationRenderer& render,
      const std::optional<store::NewIdempotency>& idempotency) override;
  std::optional<store::CalibrationRecord> FindCalibration(std::string_view id) override;
  store::ThermalSetRecord AddThermalSet(const store::NewThermalSet& set,
                                        const store::ThermalSetRenderer& render) override;
  std::optional<store::ThermalSetRecord> FindThermalSet(std::string_view id) override;
  std::optional<store::RawSamples> FindRawSamples(std::string_view calibration_id) override;
  store::Page<store::CalibrationRecord> ListCalibrations(std::string_view serial,
                                                         const store::PageRequest& page) override;
  std::optional<store::ParameterSetVersion> FindCurrentParameters(std::string_view serial) override;
  std::optional<store::ParameterSetVersion> FindParameters(std::string_view serial,
                                                           std::int64_t version) override;
  store::Page<store::ParameterSetVersion> ListCurrentParameters(
      store::Timestamp updated_since, const store::PageRequest& page) override;
  std::optional<store::SensorSummary> FindSensor(std::string_view serial) override;
  store::Page<store::SensorSummary> ListSensors(const store::PageRequest& page) override;
  std::optional<store::IdempotencyRecord> FindIdempotency(std::string_view scope,
                                                          std::string_view key) override;
  using store::Store::CreateApiKey;
  store::CreatedApiKey CreateApiKey(store::Role role, std::string_view label,
                                    std::string_view station_id) override;
  store::CheckStandard AddCheckStandard(const store::CheckStandard& standard) override;
  std::vector<store::CheckStandard> ListCheckStandards(std::string_view station_id) override;
  store::StationEvent AddStationEvent(const store::NewStationEvent& event) override;
  std::vector<store::StationEvent> ListStationEvents(std::string_view station_id,
                                                     std::optional<store::StationEventKind> kind,
                                                     int limit) override;
  std::vector<store::StationRun> ListStationRuns(const store::StationRunQuery& query) override;
  std::int64_t CountStationRuns(const store::StationRunQuery& query) override;
  std::optional<store::StationSummary> FindStation(std::string_view station_id) override;
  std::vector<store::StationSummary> ListStations() override;
  store::InstallationRecord AddInstallation(const store::NewInstallation& installation,
                                            const store::InstallationRenderer& render) override;
  std::optional<store::InstallationRecord> FindInstallation(
      std::string_view product_serial, std::optional<std::int64_t> version) override;
  std::vector<store::InstallationRecord> ListInstallations(std::string_view product_serial,
                                                           int limit) override;
  std::optional<store::RawSamples> FindInstallationSamples(
      std::string_view installation_id) override;
  store::CheckRecord AddCheck(const store::NewCheck& check,
                              const store::CheckRenderer& render) override;
  std::vector<store::CheckRecord> ListChecks(store::CheckSubject subject, std::string_view serial,
                                             int limit) override;
  std::optional<store::RawSamples> FindCheckSamples(std::string_view check_id) override;
  store::ApiKeyImportResult ImportApiKeys(const std::vector<store::ApiKeyToImport>& keys) override;
  std::optional<store::ApiKeyInfo> Authenticate(std::string_view token) override;
  bool RevokeApiKey(std::string_view key_id) override;
  std::vector<store::ApiKeyInfo> ListApiKeys() override;
  std::int64_t CountActiveApiKeys() override;
  /// Always throws StorageError (kUnavailable): a PostgreSQL database is copied with pg_dump.
  void Backup(const std::string& path) override;
  store::StoreHealth Health() noexcept override;

  /// The highest version recorded in magcal_schema_version.
  int SchemaVersion();

 private:
  explicit PostgresStore(const PostgresStoreOptions& options);

  /// Runs `read` on a pooled connection; once more on a fresh one if a reused connection
  /// turned out to be broken (the server restarted since it was last used).
  template <typename T>
  T Read(const std::function<T(pg::Connection&)>& read);
  /// Runs `write` in a transaction holding the store's write lock, and commits.
  template <typename T>
  T Write(const std::function<T(pg::Connection&)>& write);

  std::unique_ptr<pg::Pool> pool_;
};

}  // namespace magcal::storage
