#pragma once
// The SQLite implementation of magcal::store::Store.
//
// One writer connection (behind a mutex; every write is BEGIN IMMEDIATE ... COMMIT) and
// a pool of reader connections, WAL journal, synchronous=FULL (a commit is on disk when
// AddCalibration returns), foreign keys on for every connection, busy_timeout so that
// lock waits never surface as SQLITE_BUSY under normal load, prepared statements cached
// per connection. WAL checkpoints run on a thread of their own after each calibration
// (sqlite_checkpointer.h), not inside the request. The schema is migrated on Open
// (storage/migrations/, PRAGMA user_version); a database written by a newer magcal is refused.
//
// ":memory:" opens a private in-memory database served by ONE connection for reads and
// writes: separate connections would each see their own empty database, and sharing one
// through a shared-cache URI brings table-level locks that fail with SQLITE_LOCKED without
// honouring busy_timeout (and no WAL), so a pool would add failure modes but no parallelism.

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "magcal/store/store.h"

namespace magcal::storage {

class Connection;
class WalCheckpointer;

struct SqliteStoreOptions {
  /// A file path, or ":memory:" for a private in-memory database.
  std::string path;
  /// Reader connections in the pool (ignored for ":memory:"); at least 1.
  int reader_connections = 4;
  /// How long a connection waits for a lock before giving up with SQLITE_BUSY.
  int busy_timeout_ms = 10000;

  /// True when the options can be used; else `*why` (if given) says what is wrong.
  [[nodiscard]] bool IsValid(std::string* why) const;
};

class SqliteStore final : public store::Store {
 public:
  /// Opens (creating if needed) and migrates the database. Throws store::StorageError
  /// (kUnavailable) if it cannot be opened, is not an SQLite database, or has a schema
  /// newer than this binary knows; magcal::Error(kInvalidArgument) for invalid options.
  static std::unique_ptr<SqliteStore> Open(const SqliteStoreOptions& options);
  ~SqliteStore() override;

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
  void Backup(const std::string& path) override;
  store::StoreHealth Health() noexcept override;

  /// PRAGMA integrity_check: "ok", or the problems SQLite found (one per line).
  std::string IntegrityCheck();
  /// PRAGMA user_version of the open database.
  int SchemaVersion();
  [[nodiscard]] const std::string& path() const { return options_.path; }

 private:
  class ReaderLease;
  explicit SqliteStore(SqliteStoreOptions options);

  SqliteStoreOptions options_;
  bool in_memory_ = false;
  std::mutex writer_mutex_;
  std::unique_ptr<Connection> writer_;

  std::mutex pool_mutex_;
  std::condition_variable pool_cv_;
  std::vector<std::unique_ptr<Connection>> readers_;
  std::vector<Connection*> idle_readers_;
  // Last: stopped before the connections close (a file database only).
  std::unique_ptr<WalCheckpointer> checkpointer_;
};

}  // namespace magcal::storage
