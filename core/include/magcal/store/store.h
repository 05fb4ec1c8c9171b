#pragma once
// The storage interface of magcal. core owns it; storage/ implements it on SQLite
// (magcal::storage::SqliteStore) and on PostgreSQL (magcal::storage::PostgresStore).
// The HTTP layer talks only to this class.
//
// Thread-safety: every method may be called from any number of threads at once.
// Failures of the database throw StorageError (magcal/store/storage_error.h);
// bad arguments (a malformed page token, a page size out of range) throw
// magcal::Error(kInvalidArgument). "Not found" is an empty optional, not an exception.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/store/product_records.h"
#include "magcal/store/records.h"
#include "magcal/store/storage_error.h"

namespace magcal::store {

/// Called inside the write transaction with the assigned id, version and time.
/// It must be quick, must not call back into the store (it would deadlock), and
/// may throw: the transaction is then rolled back and the exception propagates.
using CalibrationRenderer =
    std::function<RenderedCalibration(const NewCalibration&, const Assigned&)>;

/// AddThermalSet's renderer: the same contract as CalibrationRenderer.
using ThermalSetRenderer = std::function<RenderedThermalSet(const NewThermalSet&, const Assigned&)>;

/// The outcome of AddCalibration.
struct AddCalibrationResult {
  /// True when an idempotency record with the same (scope, key) already existed:
  /// nothing was written and `calibration` is the one the earlier request created.
  /// Compare `idempotency.fingerprint` with the new body's to tell a repeat from misuse.
  bool replayed = false;
  CalibrationRecord calibration;
  std::optional<IdempotencyRecord> idempotency;  ///< the stored record, if a key was given
};

class Store {
 public:
  virtual ~Store() = default;
  Store() = default;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // ---- calibrations and parameter sets -------------------------------------------------

  /// Writes one calibration, its raw samples and (if given) its idempotency record in ONE
  /// transaction. The store assigns the id, the time and, for an accepted calibration, the
  /// next version of its serial (1, 2, 3…, no gaps, no duplicates under concurrency), then
  /// calls `render` to get the document and digest. The idempotency record's answer body
  /// is the rendered document. Returns only after the commit is durable.
  virtual AddCalibrationResult AddCalibration(const NewCalibration& calibration,
                                              const CalibrationRenderer& render,
                                              const std::optional<NewIdempotency>& idempotency) = 0;

  /// What AddCalibration would compute from these raw samples before writing them (the
  /// digest and the compressed form: the costly part, tens of ms per 10 MB), computed now
  /// so that a caller can overlap it with other work; thread-safe, touches no data.
  /// `sha256_hex`: the bytes' SHA-256 if the caller has it already (hashed as they
  /// arrived), taken as it is. nullopt: this store has nothing to prepare.
  [[nodiscard]] virtual std::optional<EncodedSamples> EncodeSamples(
      std::string_view bytes, std::string_view content_encoding,
      const std::optional<std::string>& sha256_hex) const {
    (void)bytes;
    (void)content_encoding;
    (void)sha256_hex;
    return std::nullopt;
  }

  /// The calibration with this id.
  virtual std::optional<CalibrationRecord> FindCalibration(std::string_view id) = 0;

  /// The raw samples of a calibration, byte-identical to what was received.
  virtual std::optional<RawSamples> FindRawSamples(std::string_view calibration_id) = 0;

  /// A sensor's calibrations (accepted and rejected), newest first.
  virtual Page<CalibrationRecord> ListCalibrations(std::string_view serial,
                                                   const PageRequest& page) = 0;

  /// The current parameter set of a serial: its latest version, an accepted calibration's
  /// or a thermal set's.
  virtual std::optional<ParameterSetVersion> FindCurrentParameters(std::string_view serial) = 0;

  /// One pinned version of a serial's parameter set (a calibration's or a thermal set's).
  virtual std::optional<ParameterSetVersion> FindParameters(std::string_view serial,
                                                            std::int64_t version) = 0;

  /// The current parameter set of every sensor whose current set was stored at or after
  /// `updated_since` (inclusive), oldest first. Clients polling for changes should pass
  /// the largest `created_at` they have received (stored times strictly increase in
  /// commit order, so nothing committed later can sort before it).
  virtual Page<ParameterSetVersion> ListCurrentParameters(Timestamp updated_since,
                                                          const PageRequest& page) = 0;

  /// Summary of a sensor, or nothing if no calibration of it was stored.
  virtual std::optional<SensorSummary> FindSensor(std::string_view serial) = 0;

  /// Every sensor with at least one stored calibration (accepted or rejected), in
  /// ascending byte order of the serial, `page.page_size` (1 … kMaxPageSize) at a time;
  /// each summary is what FindSensor gives for it. A page token names the last serial
  /// of its page, so a listing that pages on while calibrations are stored neither
  /// repeats nor skips a sensor that existed when it started (a new sensor shows up
  /// if its serial sorts after the token). Each page is one ordered index walk of at
  /// most page_size + 1 sensors, bounded in time and memory by the page size.
  virtual Page<SensorSummary> ListSensors(const PageRequest& page) = 0;

  // ---- thermal parameter sets (docs/spec/api.md §10) ------------------------------------

  /// Writes one thermal set and its links to its plateau calibrations in ONE transaction.
  /// The store assigns the id, the time and the next version of the serial's one sequence
  /// (the one AddCalibration takes versions from: no gaps, no duplicates), calls `render`,
  /// and makes the set the serial's current one. Throws magcal::Error(kUnprocessable),
  /// writing nothing, when a plateau id is not an accepted calibration of the serial.
  virtual ThermalSetRecord AddThermalSet(const NewThermalSet& set,
                                         const ThermalSetRenderer& render) = 0;

  /// The thermal set with this id.
  virtual std::optional<ThermalSetRecord> FindThermalSet(std::string_view id) = 0;

  // ---- idempotency ---------------------------------------------------------------------

  /// The idempotency record for (scope, key), if a request with that key was stored.
  virtual std::optional<IdempotencyRecord> FindIdempotency(std::string_view scope,
                                                           std::string_view key) = 0;

  // ---- API keys ------------------------------------------------------------------------

  /// Creates a key. The plaintext token is returned here only; the store keeps a salted hash.
  /// `station_id` binds a station key to one station (docs/spec/api.md §1.3; "" for none).
  virtual CreatedApiKey CreateApiKey(Role role, std::string_view label,
                                     std::string_view station_id) = 0;
  CreatedApiKey CreateApiKey(Role role, std::string_view label) {
    return CreateApiKey(role, label, {});
  }

  /// Imports keys generated elsewhere, all or none (one transaction); idempotent, so
  /// that a server may import its Secret at every start. A revoked key stays
  /// revoked. Throws kInvalidArgument, naming the key's position (1-based) and id,
  /// for a malformed token, a label over 200 characters, two entries of one id, or
  /// an id stored with another secret or role.
  virtual ApiKeyImportResult ImportApiKeys(const std::vector<ApiKeyToImport>& keys) = 0;

  /// The key's info if `token` is a valid, unrevoked key (constant-time comparison).
  virtual std::optional<ApiKeyInfo> Authenticate(std::string_view token) = 0;

  /// Revokes a key by id. False if there is no such key or it was already revoked.
  virtual bool RevokeApiKey(std::string_view key_id) = 0;

  /// All keys, revoked ones included, oldest first.
  virtual std::vector<ApiKeyInfo> ListApiKeys() = 0;

  /// Number of keys not revoked (the server may run open on loopback only when 0).
  virtual std::int64_t CountActiveApiKeys() = 0;

  // ---- stations (docs/spec/model.md §16) ------------------------------------------------

  /// Registers `serial` as a check standard of its station. Throws kConflict, naming both,
  /// when that serial is registered there already.
  virtual CheckStandard AddCheckStandard(const CheckStandard& standard) = 0;

  /// The check standards of a station, oldest first.
  virtual std::vector<CheckStandard> ListCheckStandards(std::string_view station_id) = 0;

  /// Appends an event to a station's history (nothing is updated or deleted).
  virtual StationEvent AddStationEvent(const NewStationEvent& event) = 0;

  /// A station's events of one kind (every kind: nullopt), newest first, at most `limit`.
  virtual std::vector<StationEvent> ListStationEvents(std::string_view station_id,
                                                      std::optional<StationEventKind> kind,
                                                      int limit) = 0;

  /// Runs of a station's history (AddCalibration with `station_run`), as the query says.
  virtual std::vector<StationRun> ListStationRuns(const StationRunQuery& query) = 0;

  /// How many runs ListStationRuns would give without a limit.
  virtual std::int64_t CountStationRuns(const StationRunQuery& query) = 0;

  /// The station, if any calibration, key or check standard names it.
  virtual std::optional<StationSummary> FindStation(std::string_view station_id) = 0;

  /// Every station, by id, at most 1000.
  virtual std::vector<StationSummary> ListStations() = 0;

  // ---- products (docs/spec/api.md §11) -------------------------------------------------

  /// Writes one installation with its raw samples in ONE transaction. The store assigns
  /// the id, the time and, for an accepted one, the next version of its product serial
  /// (1, 2, 3…, no gaps), then calls `render` for the document and digest. Throws
  /// kInvalidArgument for a malformed serial or non-finite numbers, kConflict when
  /// `factory_calibration_id` names no stored calibration.
  virtual InstallationRecord AddInstallation(const NewInstallation& installation,
                                             const InstallationRenderer& render) = 0;

  /// A product's installation of this version, or (nullopt) its current one: the newest
  /// accepted installation.
  virtual std::optional<InstallationRecord> FindInstallation(
      std::string_view product_serial, std::optional<std::int64_t> version) = 0;

  /// A product's installations (accepted and rejected), newest first, at most `limit`
  /// (1 … kMaxProductListing).
  virtual std::vector<InstallationRecord> ListInstallations(std::string_view product_serial,
                                                            int limit) = 0;

  /// The raw samples of an installation, byte-identical to what was received.
  virtual std::optional<RawSamples> FindInstallationSamples(std::string_view installation_id) = 0;

  /// Appends an acceptance check with its raw poses (the store assigns id and time and calls
  /// `render` for the document).
  virtual CheckRecord AddCheck(const NewCheck& check, const CheckRenderer& render) = 0;

  /// The checks of a sensor's or a product's set, newest first, at most `limit`
  /// (1 … kMaxProductListing).
  virtual std::vector<CheckRecord> ListChecks(CheckSubject subject, std::string_view serial,
                                              int limit) = 0;

  /// The raw poses of a check, byte-identical to what was received.
  virtual std::optional<RawSamples> FindCheckSamples(std::string_view check_id) = 0;

  // ---- operations ----------------------------------------------------------------------

  /// Writes a consistent copy of the whole database to a new file `path` while the store
  /// keeps serving (readers and writers are not blocked). Fails if `path` exists.
  virtual void Backup(const std::string& path) = 0;

  /// Whether the database is open and migrated (for /readyz). Never throws.
  virtual StoreHealth Health() noexcept = 0;
};

}  // namespace magcal::store
