#pragma once
// The rows both stores read back, in one place: the column lists of the SELECTs (plain SQL,
// the same in SQLite's and PostgreSQL's dialect) and the readers that turn a result row into
// a store record by the columns' positions in those lists. A list and its reader change
// together, so they live together. `Row` is the backend's row accessor (StatementRow in
// sqlite_connection.h, pg::RowView in postgres_connection.h): Text, Real, Int, OptionalInt and
// Bool of a column index.

#include <cstdint>
#include <optional>
#include <string>

#include "magcal/store/records.h"
#include "magcal/store/timestamp.h"

// Unit, matrix row-major, offset: 13 columns.
#define MAGCAL_PARAMETER_COLUMNS \
  "c.unit, c.m11, c.m12, c.m13, c.m21, c.m22, c.m23, c.m31, c.m32, c.m33, c.c1, c.c2, c.c3"
// Every column of a calibration but its seq (ReadCalibration).
#define MAGCAL_CALIBRATION_COLUMNS                                                            \
  "c.id, c.serial, c.status, c.version, c.created_us, c.station_id, c.method, "               \
  "c.site_latitude_deg, c.site_longitude_deg, c.site_altitude_m, c.site_date, c.ref_source, " \
  "c.ref_north_nT, c.ref_east_nT, c.ref_down_nT, c.ref_total_nT, c.ref_inclination_deg, "     \
  "c.ref_declination_deg, c.quality_passed, c.parameter_digest, "                             \
  "c.document, " MAGCAL_PARAMETER_COLUMNS
// A parameter-set version (ReadParameterSet).
#define MAGCAL_PARAMETER_SET_COLUMNS \
  "c.serial, c.version, c.id, c.created_us, c.parameter_digest, " MAGCAL_PARAMETER_COLUMNS
// The current set of a sensor: its latest version, a thermal set's (t) when one holds it, else
// the accepted calibration's (c) that current_seq names (ReadParameterSet). A WHERE follows.
#define MAGCAL_CURRENT_SET_SELECT                                                                  \
  "SELECT s.serial, s.current_version, coalesce(t.id, c.id), coalesce(t.created_us, "              \
  "c.created_us), "                                                                                \
  "coalesce(t.parameter_digest, c.parameter_digest), coalesce(t.unit, c.unit), "                   \
  "coalesce(t.m11, c.m11), coalesce(t.m12, c.m12), coalesce(t.m13, c.m13), "                       \
  "coalesce(t.m21, c.m21), coalesce(t.m22, c.m22), coalesce(t.m23, c.m23), "                       \
  "coalesce(t.m31, c.m31), coalesce(t.m32, c.m32), coalesce(t.m33, c.m33), "                       \
  "coalesce(t.c1, c.c1), coalesce(t.c2, c.c2), coalesce(t.c3, c.c3), coalesce(t.temperature, '') " \
  "FROM sensors s JOIN calibrations c ON c.seq = s.current_seq "                                   \
  "LEFT JOIN thermal_sets t ON t.serial = s.serial AND t.version = s.current_version "
// One pinned version of a serial (placeholders P1 serial, P2 version): a calibration's or a
// thermal set's, whichever holds it (ReadParameterSet).
#define MAGCAL_VERSION_SELECT(P1, P2)                                                    \
  "SELECT " MAGCAL_PARAMETER_SET_COLUMNS ", '' FROM calibrations c WHERE c.serial = " P1 \
  " AND c.version = " P2 " UNION ALL SELECT " MAGCAL_PARAMETER_SET_COLUMNS               \
  ", c.temperature FROM thermal_sets c WHERE c.serial = " P1 " AND c.version = " P2
// The serial's latest version in its one sequence (placeholder P: the serial); NULL for none.
#define MAGCAL_MAX_VERSION(P)                                                        \
  "SELECT max(v) FROM (SELECT max(version) AS v FROM calibrations WHERE serial = " P \
  " UNION ALL SELECT max(version) FROM thermal_sets WHERE serial = " P ") AS x"
// The last stored time of the whole store (calibrations and thermal sets), 0 for none.
#define MAGCAL_LAST_CREATED                                                                     \
  "SELECT coalesce(max(u), 0) FROM (SELECT (SELECT created_us FROM calibrations ORDER BY seq "  \
  "DESC LIMIT 1) AS u UNION ALL SELECT (SELECT created_us FROM thermal_sets ORDER BY seq DESC " \
  "LIMIT 1)) AS x"
// Every column of a thermal set (aliased c, so the parameter columns read it), then its seq
// (ReadThermalSet).
#define MAGCAL_THERMAL_SET_COLUMNS                                                           \
  "c.id, c.serial, c.version, c.created_us, c.parameter_digest, c.temperature, c.document, " \
  "c.request, " MAGCAL_PARAMETER_COLUMNS ", c.seq"
// The plateau calibration ids of a thermal set, in order. Its seq is the one parameter.
#define MAGCAL_THERMAL_PLATEAUS_SELECT                                                        \
  "SELECT k.id FROM thermal_set_plateaus p JOIN calibrations k ON k.seq = p.calibration_seq " \
  "WHERE p.thermal_seq = "
// A sensor's summary: its row, its calibration count, its newest calibration (the largest
// seq of its serial, from the calibrations_by_serial index) and its thermal set count;
// ReadSensorSummary. A WHERE follows.
#define MAGCAL_SENSOR_SUMMARY                                           \
  "SELECT s.serial, s.first_seen_us, s.current_version, s.updated_us, " \
  "(SELECT count(*) FROM calibrations c WHERE c.serial = s.serial), "   \
  "l.id, l.status, l.created_us, "                                      \
  "(SELECT count(*) FROM thermal_sets t WHERE t.serial = s.serial) "    \
  "FROM sensors s LEFT JOIN calibrations l ON l.seq = "                 \
  "(SELECT max(c.seq) FROM calibrations c WHERE c.serial = s.serial) "
// An idempotency record with its calibration's id (ReadIdempotency). A WHERE follows.
#define MAGCAL_IDEMPOTENCY_SELECT                                                             \
  "SELECT i.scope, i.key, i.fingerprint, c.id, i.answer_status, i.answer_body, i.created_us " \
  "FROM idempotency i JOIN calibrations c ON c.seq = i.calibration_seq "
// An API key's public columns (ReadKeyInfo); with MAGCAL_STORED_KEY_COLUMNS also its salt
// and hash (ReadStoredKey).
#define MAGCAL_API_KEY_COLUMNS "id, role, label, created_us, revoked_us, coalesce(station_id, '')"
#define MAGCAL_STORED_KEY_COLUMNS MAGCAL_API_KEY_COLUMNS ", salt, secret_sha256"

namespace magcal::storage::rows {

/// The columns of MAGCAL_CALIBRATION_COLUMNS.
inline constexpr int kCalibrationColumnCount = 34;

/// Calls `f` with M row by row, then c: the order of the parameter columns.
template <typename F>
void ForEachParameter(const SensorModel& model, F&& f) {
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) f(model.matrix(r, k));
  }
  for (int r = 0; r < 3; ++r) f(model.offset(r));
}

template <typename Row>
store::ParameterSet ReadParameters(const Row& row, int col) {
  store::ParameterSet p;
  p.unit = row.Text(col);
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) p.model.matrix(r, k) = row.Real(col + 1 + 3 * r + k);
  }
  for (int r = 0; r < 3; ++r) p.model.offset(r) = row.Real(col + 10 + r);
  return p;
}

template <typename Row>
store::CalibrationRecord ReadCalibration(const Row& row) {
  store::CalibrationRecord c;
  c.id = row.Text(0);
  c.serial = row.Text(1);
  c.status = store::CalibrationStatusFromWireName(row.Text(2))
                 .value_or(store::CalibrationStatus::kRejected);
  c.version = row.OptionalInt(3);
  c.created_at = store::FromUnixMicros(row.Int(4));
  c.station_id = row.Text(5);
  c.method = ParseMethod(row.Text(6)).value_or(Method::kRobust);  // written by ToString
  c.site = {row.Real(7), row.Real(8), row.Real(9), row.Text(10)};
  c.reference = {row.Text(11), row.Real(12), row.Real(13), row.Real(14),
                 row.Real(15), row.Real(16), row.Real(17)};
  c.quality_passed = row.Bool(18);
  c.parameter_digest = row.Text(19);
  c.document = row.Text(20);
  c.parameters = ReadParameters(row, 21);
  return c;
}

template <typename Row>
store::ParameterSetVersion ReadParameterSet(const Row& row) {
  store::ParameterSetVersion p;
  p.serial = row.Text(0);
  p.version = row.Int(1);
  p.calibration_id = row.Text(2);
  p.created_at = store::FromUnixMicros(row.Int(3));
  p.digest = row.Text(4);
  p.parameters = ReadParameters(row, 5);
  p.temperature = row.Text(18);
  return p;
}

/// A thermal set's columns (MAGCAL_THERMAL_SET_COLUMNS) but its plateaus; the seq is at 21.
template <typename Row>
store::ThermalSetRecord ReadThermalSet(const Row& row) {
  store::ThermalSetRecord t;
  t.id = row.Text(0);
  t.serial = row.Text(1);
  t.version = row.Int(2);
  t.created_at = store::FromUnixMicros(row.Int(3));
  t.parameter_digest = row.Text(4);
  t.temperature = row.Text(5);
  t.document = row.Text(6);
  t.request = row.Text(7);
  t.parameters = ReadParameters(row, 8);
  return t;
}
inline constexpr int kThermalSeqColumn = 21;

template <typename Row>
store::SensorSummary ReadSensorSummary(const Row& row) {
  store::SensorSummary s;
  s.serial = row.Text(0);
  s.first_seen = store::FromUnixMicros(row.Int(1));
  s.current_version = row.OptionalInt(2);
  // Versions are one sequence across accepted calibrations and thermal sets.
  s.accepted_count = s.current_version.value_or(0) - row.Int(8);
  if (const auto updated = row.OptionalInt(3); updated && s.current_version) {
    s.current_created_at = store::FromUnixMicros(*updated);
  }
  s.calibration_count = row.Int(4);
  if (const auto created = row.OptionalInt(7)) {
    s.latest = store::LatestCalibration{row.Text(5),
                                        store::CalibrationStatusFromWireName(row.Text(6))
                                            .value_or(store::CalibrationStatus::kRejected),
                                        store::FromUnixMicros(*created)};
  }
  return s;
}

template <typename Row>
store::IdempotencyRecord ReadIdempotency(const Row& row) {
  store::IdempotencyRecord r;
  r.scope = row.Text(0);
  r.key = row.Text(1);
  r.fingerprint = row.Text(2);
  r.calibration_id = row.Text(3);
  r.answer_status = static_cast<int>(row.Int(4));
  r.answer_body = row.Text(5);
  r.created_at = store::FromUnixMicros(row.Int(6));
  return r;
}

template <typename Row>
store::ApiKeyInfo ReadKeyInfo(const Row& row) {
  store::ApiKeyInfo k;
  k.id = row.Text(0);
  k.role = store::RoleFromWireName(row.Text(1)).value_or(store::Role::kReader);
  k.label = row.Text(2);
  k.created_at = store::FromUnixMicros(row.Int(3));
  if (const auto revoked = row.OptionalInt(4)) k.revoked_at = store::FromUnixMicros(*revoked);
  k.station_id = row.Text(5);
  return k;
}

/// An API key as stored: what the interface serves, and the salted hash it is checked by.
struct StoredKey {
  store::ApiKeyInfo info;
  std::string salt, hash;
};

template <typename Row>
StoredKey ReadStoredKey(const Row& row) {
  return StoredKey{ReadKeyInfo(row), row.Text(6), row.Text(7)};
}

}  // namespace magcal::storage::rows
