#pragma once
// The records the store keeps. Plain values: no SQL, no JSON. The API layer renders
// the full calibration resource (JSON) and hands it in as opaque text; the store keeps
// the fields it must query on (serial, status, version, time, parameters) as columns.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/estimate/calibration_options.h"
#include "magcal/model/sensor_model.h"
#include "magcal/model/site.h"
#include "magcal/store/timestamp.h"

namespace magcal::store {

/// docs/spec/api.md "status": accepted when every quality gate passed, else rejected.
enum class CalibrationStatus { kAccepted, kRejected };
/// "accepted" / "rejected".
std::string_view WireName(CalibrationStatus status);
std::optional<CalibrationStatus> CalibrationStatusFromWireName(std::string_view name);

/// The site of a calibration (docs/spec/api.md "site"): magcal::Site (magcal/model/site.h).
using magcal::Site;

/// The reference field the fit used (docs/spec/api.md "reference_field"):
/// magcal::ReferenceFieldUsed.
using ReferenceFieldRecord = magcal::ReferenceFieldUsed;

/// The estimated model V = M·B_body + c (docs/spec/model.md §4.5) and the unit of V.
struct ParameterSet {
  std::string unit;   ///< output unit of V: "V", "counts", "nT", "uT", "mG", "gauss"
  SensorModel model;  ///< matrix in `unit` per nT, offset in `unit`
};

/// The raw sample body exactly as received. The store may compress it internally;
/// it always hands back these bytes unchanged.
struct RawSamples {
  std::string content_type;      ///< e.g. "text/csv", "application/json"
  std::string content_encoding;  ///< "" or "identity" for none, else e.g. "gzip" (bytes as sent)
  std::string bytes;             ///< the body, byte for byte
};

/// The raw body as a store keeps it: its SHA-256 and, when compressing pays, the
/// compressed bytes. AddCalibration computes it itself unless given (Store::EncodeSamples
/// lets a caller compute it ahead, on another thread, while it parses and solves).
struct EncodedSamples {
  std::string sha256_hex;  ///< of the bytes as received
  bool deflated = false;   ///< true: `deflated_bytes` holds the store's compressed form
                           ///< (a zstd frame, storage/src/raw_codec.h); false: as is
  std::string deflated_bytes;
};

/// What the store assigns when it writes a calibration; handed to the renderer.
struct Assigned {
  std::string id;                       ///< 128-bit random id, 32 lower-case hex digits
  std::optional<std::int64_t> version;  ///< 1, 2, 3… per serial for accepted ones; none if rejected
  Timestamp created_at;  ///< commit order: strictly increasing across the whole store
};

/// What the API renders once the store has assigned id, version and time.
struct RenderedCalibration {
  std::string document;  ///< the full calibration resource (docs/spec/api.md), opaque to the store
  std::string parameter_digest;  ///< "sha256:…" of the canonical parameter JSON ("" if rejected)
};

/// docs/spec/model.md §16.1: which chart family a calibration's monitored values feed.
enum class StationRunKind { kCheckStandard, kProduction };
/// "check_standard" / "production".
std::string_view WireName(StationRunKind kind);

/// One monitored quantity of one calibration (model.md §16.1), in the unit its name ends in.
struct MonitoredValue {
  std::string quantity;
  double value = 0.0;
};

/// A calibration to be written (everything the API computed).
struct NewCalibration {
  std::string serial;  ///< [A-Za-z0-9._-]{1,64}
  CalibrationStatus status = CalibrationStatus::kRejected;
  std::string station_id;
  Method method = Method::kRobust;  ///< the method actually used: never kAuto
  Site site;
  ReferenceFieldRecord reference;
  ParameterSet parameters;
  bool quality_passed = false;
  RawSamples samples;
  /// The store's own EncodeSamples(samples), if computed ahead; else AddCalibration does it.
  std::optional<EncodedSamples> encoded;
  /// Set with a station_id: the monitored values are kept, in the same transaction, as one
  /// run of the station's history (model.md §16); `monitored` may be empty (nothing to chart).
  std::optional<StationRunKind> station_run;
  std::vector<MonitoredValue> monitored;
};

/// One run of a station's history: a calibration's monitored values.
struct StationRun {
  std::string calibration_id;
  std::string serial;
  Timestamp created_at;
  StationRunKind kind = StationRunKind::kProduction;
  bool quality_passed = false;  ///< every quality gate passed (the charts take only these)
  std::vector<MonitoredValue> values;
};

/// Which runs of a station to read: only those whose quality gates all passed (what the
/// charts take, model.md §16.1), of one kind (and serial, "" for any), created after
/// `after` (exclusive), at most `limit` (1 … 100000), oldest or newest first.
struct StationRunQuery {
  std::string station_id;
  StationRunKind kind = StationRunKind::kProduction;
  std::string serial;
  std::optional<Timestamp> after;
  int limit = 1000;
  bool newest_first = false;
  /// Only these monitored values of each run (empty: every one): a reader that charts a few
  /// quantities does not decode the rest.
  std::vector<std::string> quantities;
};

/// A sensor registered as a check standard of a station (model.md §16.1).
struct CheckStandard {
  std::string station_id;
  std::string serial;
  std::int64_t interval_s = 0;  ///< it must be re-run at least this often
  std::string registered_by;    ///< key id of the admin ("" in open mode)
  Timestamp created_at;
};

/// What happened to a station, append-only (model.md §16.3): a corrective action, an
/// explicit re-baseline, or a status change with its cause.
enum class StationEventKind { kAction, kRebaseline, kStatus };
/// "action" / "rebaseline" / "status".
std::string_view WireName(StationEventKind kind);

struct NewStationEvent {
  std::string station_id;
  StationEventKind kind = StationEventKind::kAction;
  std::string text;  ///< the action, the reason, or "<status>: <cause>"
  std::string who;   ///< as the admin wrote it (≤ 200 characters)
  Timestamp at;      ///< when it happened (the admin's time; the store keeps its own too)
};

struct StationEvent {
  std::int64_t seq = 0;  ///< commit order within the store
  std::string station_id;
  StationEventKind kind = StationEventKind::kAction;
  std::string text;
  std::string who;
  Timestamp at;
  Timestamp created_at;
};

/// A station the store has seen: a calibration with its id, a key bound to it, or a
/// registered check standard.
struct StationSummary {
  std::string id;
  std::int64_t runs = 0;  ///< calibrations kept in its history
  std::optional<Timestamp> last_run;
};

/// A stored calibration. Immutable once written.
struct CalibrationRecord {
  std::string id;
  std::string serial;
  CalibrationStatus status = CalibrationStatus::kRejected;
  std::optional<std::int64_t> version;  ///< parameter-set version; none for rejected ones
  Timestamp created_at;
  std::string station_id;
  Method method = Method::kRobust;  ///< stored as its wire name
  Site site;
  ReferenceFieldRecord reference;
  ParameterSet parameters;
  bool quality_passed = false;
  std::string parameter_digest;  ///< "sha256:…" as rendered by the API ("" if it gave none)
  std::string document;          ///< the full calibration resource as rendered by the API
};

/// One parameter-set version: what `GET /v1/sensors/{serial}/parameters` serves.
struct ParameterSetVersion {
  std::string serial;
  std::int64_t version = 0;
  std::string calibration_id;
  Timestamp created_at;  ///< when this version was stored (= its calibration's created_at)
  ParameterSet parameters;
  std::string digest;  ///< "sha256:…", the parameter_digest of the calibration
  /// A thermal set's `temperature` block as the API rendered it (docs/spec/api.md §4.3),
  /// opaque to the store; "" for the set of a calibration. `calibration_id` is then the
  /// thermal set's id.
  std::string temperature;
};

/// A thermal parameter set to be written (docs/spec/api.md §10, model.md §18): the thermal
/// model fitted across accepted plateau calibrations of one sensor, whose verdict passed. It
/// takes the next version of the sensor's one version sequence (shared with its accepted
/// calibrations) and becomes its current parameter set.
struct NewThermalSet {
  std::string serial;
  ParameterSet parameters;               ///< M and c at T₀ (the model's value there)
  std::vector<std::string> plateau_ids;  ///< accepted calibrations of `serial`, in body order
  std::string request;                   ///< the request body exactly as received (JSON)
};

/// What the API renders once the store has assigned id, version and time.
struct RenderedThermalSet {
  std::string document;          ///< the full thermal-model answer, opaque to the store
  std::string temperature;       ///< the parameter set's `temperature` block
  std::string parameter_digest;  ///< "sha256:…" of the canonical parameter JSON
};

/// A stored thermal set. Immutable once written.
struct ThermalSetRecord {
  std::string id;
  std::string serial;
  std::int64_t version = 0;
  Timestamp created_at;
  ParameterSet parameters;
  std::vector<std::string> plateau_ids;
  std::string parameter_digest;
  std::string temperature;
  std::string document;
  std::string request;
};

/// The newest calibration of a sensor (accepted or rejected).
struct LatestCalibration {
  std::string id;
  CalibrationStatus status = CalibrationStatus::kRejected;
  Timestamp created_at;
};

/// A sensor the store has seen at least one calibration for.
struct SensorSummary {
  std::string serial;
  Timestamp first_seen;                         ///< created_at of its first calibration
  std::int64_t calibration_count = 0;           ///< accepted and rejected
  std::optional<std::int64_t> current_version;  ///< none while no calibration was accepted
  /// Accepted calibrations: current_version (versions are 1, 2, 3… with no gaps) less the
  /// thermal sets, which take versions of the same sequence, or 0. Rejected ones are
  /// calibration_count − accepted_count.
  std::int64_t accepted_count = 0;
  /// When the current parameter set was stored; none while no calibration was accepted.
  std::optional<Timestamp> current_created_at;
  /// Its newest calibration. Every sensor the store writes has one; none only for a
  /// sensor row without calibrations (a database edited by other means).
  std::optional<LatestCalibration> latest;
};

/// Cursor pagination. `page_token` is opaque: "" for the first page, else a
/// `next_page_token` from an earlier answer of the same query.
struct PageRequest {
  std::string page_token;
  int page_size = 50;  ///< 1 … kMaxPageSize
};
inline constexpr int kMaxPageSize = 1000;

template <typename T>
struct Page {
  std::vector<T> items;
  std::string next_page_token;  ///< "" when this is the last page
};

/// The answer an idempotent request gave, kept so a repeat gets the same answer.
/// Unique per (scope, key).
struct IdempotencyRecord {
  std::string scope;        ///< what the key is scoped to, e.g. the serial
  std::string key;          ///< the client's Idempotency-Key header
  std::string fingerprint;  ///< digest of the request body (a repeat with another body is 422)
  std::string calibration_id;
  int answer_status = 0;    ///< HTTP status of the first answer, e.g. 201
  std::string answer_body;  ///< the first answer's body (the rendered calibration document)
  Timestamp created_at;
};

/// Idempotency data of a request that creates a calibration.
struct NewIdempotency {
  std::string scope;
  std::string key;
  std::string fingerprint;
  int answer_status = 201;
};

/// docs/spec/api.md roles.
enum class Role { kStation, kReader, kAdmin };
/// "station" / "reader" / "admin".
std::string_view WireName(Role role);
std::optional<Role> RoleFromWireName(std::string_view name);

/// An API key as listed (never its plaintext or hash).
struct ApiKeyInfo {
  std::string id;  ///< public key id (16 hex digits), also the token's prefix
  Role role = Role::kReader;
  std::string label;  ///< free text for operators ("line 2 station")
  Timestamp created_at;
  std::optional<Timestamp> revoked_at;
  /// A station key bound to this station id may post only as it (docs/spec/api.md §1.3);
  /// "" for a key bound to none (keys made before stations were first-class).
  std::string station_id;
};

/// Returned once by CreateApiKey: the only time the plaintext token exists.
struct CreatedApiKey {
  ApiKeyInfo info;
  std::string token;  ///< "<id>.<64 hex digits>"; show it to the operator and forget it
};

/// A key made elsewhere (e.g. kept in a Kubernetes Secret) to be imported.
struct ApiKeyToImport {
  Role role = Role::kReader;
  std::string label;
  std::string token;  ///< "<id>.<secret>", the form CreateApiKey prints
};

/// What ImportApiKeys did with each key of its list.
struct ApiKeyImportResult {
  int added = 0;            ///< new ids, now active
  int already_present = 0;  ///< same id, secret and role as stored: nothing to do
  int revoked = 0;          ///< same id and secret, revoked before: left revoked
  std::vector<std::string> revoked_ids;
};

/// Readiness of the store (for /readyz).
struct StoreHealth {
  bool open = false;      ///< the database answers queries
  bool migrated = false;  ///< its schema is the one this binary expects
  int schema_version = 0;
  int expected_schema_version = 0;
  std::string detail;  ///< a sentence when not ready, "" otherwise
  [[nodiscard]] bool ready() const { return open && migrated; }
};

}  // namespace magcal::store
