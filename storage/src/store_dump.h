#pragma once
// The stored rows of a store, as they are kept (not as the Store interface serves them), for
// `magcal-server migrate-store` (store_migration.h): an SQLite database is read row by row
// (SqliteDumpSource) and written to an empty PostgreSQL database row by row
// (PostgresDumpTarget), keeping everything the public interface cannot recreate: ids,
// sequence numbers (page tokens name them), versions, stored times, raw sample blobs as
// stored (compressed or not), idempotency answers, and API keys' salted hashes.
//
// Both schemas have the same tables, columns and codec names (storage/migrations/0001_initial.sql,
// 0002_api_keys.sql, 0003_zstd_codec.sql and storage/migrations/postgresql/0001_initial.sql,
// 0002_zstd_codec.sql). Rows compare with ==.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace magcal::storage {

class Connection;
namespace pg {
class Connection;
}

namespace dump {

/// A row of `sensors`.
struct SensorRow {
  std::string serial;
  std::int64_t first_seen_us = 0;
  std::optional<std::int64_t> current_version;
  std::optional<std::int64_t> current_seq;
  std::optional<std::int64_t> updated_us;
  bool operator==(const SensorRow&) const = default;
};

/// A row of `calibrations`, every column.
struct CalibrationRow {
  std::int64_t seq = 0;
  std::optional<std::int64_t> version;
  std::int64_t created_us = 0;
  bool quality_passed = false;
  /// id, serial, status, station_id, method, site_date, ref_source, unit, parameter_digest,
  /// document (kTextColumns order).
  std::array<std::string, 10> texts;
  /// site (3), reference field (6), matrix row-major (9), offset (3) (kRealColumns order).
  std::array<double, 21> reals{};
  bool operator==(const CalibrationRow&) const = default;

  [[nodiscard]] const std::string& id() const { return texts[0]; }
  [[nodiscard]] const std::string& status() const { return texts[2]; }
  [[nodiscard]] const std::string& document() const { return texts[9]; }
};

/// A row of `raw_samples`: the blob as stored ("zstd": one zstd frame, "zlib": zlib format,
/// "identity": as received), copied as is.
struct RawRow {
  std::int64_t calibration_seq = 0;
  std::string content_type;
  std::string content_encoding;
  std::string codec;
  std::int64_t size_bytes = 0;
  std::string sha256;  ///< of the bytes as received
  std::string data;
  bool operator==(const RawRow&) const = default;
};

/// A row of `idempotency`.
struct IdempotencyRow {
  std::string scope;
  std::string key;
  std::string fingerprint;
  std::int64_t calibration_seq = 0;
  std::int64_t answer_status = 0;
  std::string answer_body;
  std::int64_t created_us = 0;
  bool operator==(const IdempotencyRow&) const = default;
};

/// A row of `api_keys`: the salted hash, never a token.
struct ApiKeyRow {
  std::string id;
  std::string role;
  std::string label;
  std::string salt;
  std::string secret_sha256;
  std::int64_t created_us = 0;
  std::optional<std::int64_t> revoked_us;
  bool operator==(const ApiKeyRow&) const = default;
};

// Column lists in the order of the rows' fields, the same in both dialects.
#define MAGCAL_DUMP_SENSOR_COLUMNS "serial, first_seen_us, current_version, current_seq, updated_us"
#define MAGCAL_DUMP_CALIBRATION_COLUMNS                                                    \
  "seq, version, created_us, quality_passed, id, serial, status, station_id, method, "     \
  "site_date, ref_source, unit, parameter_digest, document, site_latitude_deg, "           \
  "site_longitude_deg, site_altitude_m, ref_north_nT, ref_east_nT, ref_down_nT, "          \
  "ref_total_nT, ref_inclination_deg, ref_declination_deg, m11, m12, m13, m21, m22, m23, " \
  "m31, m32, m33, c1, c2, c3"
#define MAGCAL_DUMP_RAW_COLUMNS \
  "calibration_seq, content_type, content_encoding, codec, size_bytes, sha256, data"
#define MAGCAL_DUMP_IDEMPOTENCY_COLUMNS \
  "scope, key, fingerprint, calibration_seq, answer_status, answer_body, created_us"
#define MAGCAL_DUMP_API_KEY_COLUMNS "id, role, label, salt, secret_sha256, created_us, revoked_us"

// Row readers over either backend's result row: `Row` has Int, OptionalInt, Real, Bool, Text
// and Bytes by column index.
template <typename Row>
SensorRow ReadSensorRow(const Row& r) {
  return {r.Text(0), r.Int(1), r.OptionalInt(2), r.OptionalInt(3), r.OptionalInt(4)};
}

template <typename Row>
CalibrationRow ReadCalibrationRow(const Row& r) {
  CalibrationRow c;
  c.seq = r.Int(0);
  c.version = r.OptionalInt(1);
  c.created_us = r.Int(2);
  c.quality_passed = r.Bool(3);
  for (std::size_t i = 0; i < c.texts.size(); ++i) c.texts[i] = r.Text(4 + static_cast<int>(i));
  for (std::size_t i = 0; i < c.reals.size(); ++i) c.reals[i] = r.Real(14 + static_cast<int>(i));
  return c;
}

template <typename Row>
RawRow ReadRawRow(const Row& r) {
  return {r.Int(0), r.Text(1), r.Text(2), r.Text(3), r.Int(4), r.Text(5), r.Bytes(6)};
}

template <typename Row>
IdempotencyRow ReadIdempotencyRow(const Row& r) {
  return {r.Text(0), r.Text(1), r.Text(2), r.Int(3), r.Int(4), r.Text(5), r.Int(6)};
}

template <typename Row>
ApiKeyRow ReadApiKeyRow(const Row& r) {
  return {r.Text(0), r.Text(1), r.Text(2), r.Text(3), r.Text(4), r.Int(5), r.OptionalInt(6)};
}

/// Reads a magcal SQLite database in one read transaction (one consistent snapshot, even
/// while a server writes to it), one row in memory at a time.
class SqliteDumpSource {
 public:
  /// Opens `path` (never creating it) and checks it is an SQLite database at this binary's
  /// schema version; throws magcal::Error(kInvalidArgument) saying why not.
  explicit SqliteDumpSource(const std::string& path);
  ~SqliteDumpSource();
  SqliteDumpSource(const SqliteDumpSource&) = delete;
  SqliteDumpSource& operator=(const SqliteDumpSource&) = delete;

  void ForEachSensor(const std::function<void(const SensorRow&)>& visit);
  /// In seq order, each calibration with its raw samples.
  void ForEachCalibration(const std::function<void(const CalibrationRow&, const RawRow&)>& visit);
  void ForEachIdempotency(const std::function<void(const IdempotencyRow&)>& visit);
  void ForEachApiKey(const std::function<void(const ApiKeyRow&)>& visit);
  /// How many installations and acceptance checks (0005_products.sql) the source holds: they
  /// are not copied yet, so a source with any is refused.
  std::array<std::int64_t, 2> CountProductRows();

 private:
  std::string path_;
  std::unique_ptr<Connection> connection_;
};

/// Writes rows into, and reads them back from, a PostgreSQL database inside the caller's
/// transaction on `connection`.
class PostgresDumpTarget {
 public:
  explicit PostgresDumpTarget(pg::Connection& connection) : c_(connection) {}

  /// A sensor without its current set (calibrations reference sensors; the current set
  /// references a calibration): SetCurrent after the calibrations.
  void InsertSensor(const SensorRow& row);
  void SetCurrent(const SensorRow& row);
  /// The calibration with its seq kept, and its raw samples.
  void InsertCalibration(const CalibrationRow& row, const RawRow& raw);
  void InsertIdempotency(const IdempotencyRow& row);
  void InsertApiKey(const ApiKeyRow& row);
  /// Sets the seq generator past `max_seq`, so new calibrations sort after migrated ones.
  void ContinueSeqAfter(std::int64_t max_seq);

  std::optional<SensorRow> FindSensor(const std::string& serial);
  std::optional<CalibrationRow> FindCalibration(std::int64_t seq);
  std::optional<RawRow> FindRaw(std::int64_t calibration_seq);
  std::optional<IdempotencyRow> FindIdempotency(const std::string& scope, const std::string& key);
  std::optional<ApiKeyRow> FindApiKey(const std::string& id);
  /// Rows of each table: sensors, calibrations, raw_samples, idempotency, api_keys.
  std::array<std::int64_t, 5> CountRows();

 private:
  pg::Connection& c_;
};

}  // namespace dump
}  // namespace magcal::storage
