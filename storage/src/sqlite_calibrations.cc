// SqliteStore: calibrations, parameter-set versions, raw samples, idempotency records.

#include <algorithm>
#include <cmath>
#include <limits>

#include "magcal/common/digest.h"
#include "magcal/storage/sqlite_store.h"
#include "raw_codec.h"
#include "reader_lease.h"
#include "sqlite_checkpointer.h"
#include "sqlite_connection.h"
#include "station_rows.h"
#include "store_rows.h"
#include "store_rules.h"

namespace magcal::storage {
namespace {

using store::CalibrationRecord;
using store::ParameterSetVersion;

// The column lists and their readers are store_rows.h's; the SQL around them is this dialect's.
constexpr const char* kSelectCalibrationById =
    "SELECT " MAGCAL_CALIBRATION_COLUMNS " FROM calibrations c WHERE c.id = ?1";
constexpr const char* kListCalibrations =
    "SELECT " MAGCAL_CALIBRATION_COLUMNS
    ", c.seq FROM calibrations c "
    "WHERE c.serial = ?1 AND c.seq < ?2 ORDER BY c.seq DESC LIMIT ?3";
constexpr const char* kSelectCurrent = MAGCAL_CURRENT_SET_SELECT "WHERE s.serial = ?1";
constexpr const char* kSelectVersion = MAGCAL_VERSION_SELECT("?1", "?2");
constexpr const char* kListCurrent = MAGCAL_CURRENT_SET_SELECT
    "WHERE s.current_version IS NOT NULL AND s.updated_us >= ?1 "
    "AND (s.updated_us, s.serial) > (?2, ?3) ORDER BY s.updated_us, s.serial LIMIT ?4";
constexpr const char* kSelectSensor = MAGCAL_SENSOR_SUMMARY "WHERE s.serial = ?1";
constexpr const char* kListSensors =
    MAGCAL_SENSOR_SUMMARY "WHERE s.serial > ?1 ORDER BY s.serial LIMIT ?2";
constexpr const char* kSelectRaw =
    "SELECT r.content_type, r.content_encoding, r.codec, r.size_bytes, r.sha256, r.data "
    "FROM calibrations c JOIN raw_samples r ON r.calibration_seq = c.seq WHERE c.id = ?1";
constexpr const char* kSelectIdempotency =
    MAGCAL_IDEMPOTENCY_SELECT "WHERE i.scope = ?1 AND i.key = ?2";

constexpr const char* kLastCreated = MAGCAL_LAST_CREATED;
constexpr const char* kMaxVersion = MAGCAL_MAX_VERSION("?1");
constexpr const char* kInsertSensor =
    "INSERT INTO sensors (serial, first_seen_us) VALUES (?1, ?2) ON CONFLICT (serial) DO NOTHING";
constexpr const char* kInsertCalibration =
    "INSERT INTO calibrations (id, serial, status, version, created_us, station_id, method, "
    "site_latitude_deg, site_longitude_deg, site_altitude_m, site_date, ref_source, "
    "ref_north_nT, ref_east_nT, ref_down_nT, ref_total_nT, ref_inclination_deg, "
    "ref_declination_deg, quality_passed, parameter_digest, document, "
    "unit, m11, m12, m13, m21, m22, m23, m31, m32, m33, c1, c2, c3) VALUES (?1, ?2, ?3, ?4, ?5, "
    "?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24, "
    "?25, ?26, ?27, ?28, ?29, ?30, ?31, ?32, ?33, ?34)";
constexpr const char* kSetCurrent =
    "UPDATE sensors SET current_version = ?2, current_seq = ?3, updated_us = ?4 "
    "WHERE serial = ?1";
constexpr const char* kInsertStationRun =
    "INSERT INTO station_runs (calibration_seq, station_id, kind, serial, calibration_id, "
    "quality_passed, created_us, monitored, series_ordinal) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, "
    "?8, ?9)";
constexpr const char* kNewestProductionOrdinal =
    MAGCAL_SERIES_NEWEST(MAGCAL_PRODUCTION_SERIES("?1"));
constexpr const char* kNewestStandardOrdinal =
    MAGCAL_SERIES_NEWEST(MAGCAL_STANDARD_SERIES("?1", "?2"));
constexpr const char* kInsertRaw =
    "INSERT INTO raw_samples (calibration_seq, content_type, content_encoding, codec, "
    "size_bytes, sha256, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)";
constexpr const char* kInsertIdempotency =
    "INSERT INTO idempotency (scope, key, fingerprint, calibration_seq, answer_status, "
    "answer_body, created_us) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)";

std::optional<CalibrationRecord> LoadCalibration(Connection& c, std::string_view id) {
  Statement st = c.Prepare(kSelectCalibrationById);
  st.BindText(1, id);
  if (!st.Step()) return std::nullopt;
  return rows::ReadCalibration(StatementRow{st});
}

std::optional<store::IdempotencyRecord> LoadIdempotency(Connection& c, std::string_view scope,
                                                        std::string_view key) {
  Statement st = c.Prepare(kSelectIdempotency);
  st.BindText(1, scope).BindText(2, key);
  if (!st.Step()) return std::nullopt;
  return rows::ReadIdempotency(StatementRow{st});
}

/// The calibration row of AddCalibration (inside its transaction).
void InsertCalibrationRow(Connection& w, const store::NewCalibration& c,
                          const store::Assigned& assigned,
                          const store::RenderedCalibration& rendered, std::int64_t now_us) {
  Statement st = w.Prepare(kInsertCalibration);
  st.BindText(1, assigned.id)
      .BindText(2, c.serial)
      .BindText(3, store::WireName(c.status))
      .BindOptional(4, assigned.version)
      .Bind(5, now_us)
      .BindText(6, c.station_id)
      .BindText(7, ToString(c.method))
      .Bind(8, c.site.latitude_deg)
      .Bind(9, c.site.longitude_deg)
      .Bind(10, c.site.altitude_m)
      .BindText(11, c.site.date)
      .BindText(12, c.reference.source)
      .Bind(13, c.reference.north_nT)
      .Bind(14, c.reference.east_nT)
      .Bind(15, c.reference.down_nT)
      .Bind(16, c.reference.total_nT)
      .Bind(17, c.reference.inclination_deg)
      .Bind(18, c.reference.declination_deg)
      .Bind(19, std::int64_t{c.quality_passed ? 1 : 0})
      .BindText(20, rendered.parameter_digest)
      .BindText(21, rendered.document)
      .BindText(22, c.parameters.unit);
  int column = 23;
  rows::ForEachParameter(c.parameters.model, [&](double v) { st.Bind(column++, v); });
  st.Run();
}

/// The raw-samples row of calibration `seq`: the body as received, compressed or not.
void InsertRawRow(Connection& w, std::int64_t seq, const store::RawSamples& s,
                  const EncodedRaw& raw) {
  Statement st = w.Prepare(kInsertRaw);
  st.Bind(1, seq)
      .BindText(2, s.content_type)
      .BindText(3, s.content_encoding)
      .BindText(4, CodecOf(raw))
      .Bind(5, static_cast<std::int64_t>(s.bytes.size()))
      .BindText(6, raw.sha256_hex)
      .BindBlob(7, raw.deflated ? std::string_view(raw.deflated_bytes) : std::string_view(s.bytes))
      .Run();
}

// The calibration as one run of its station's history (docs/spec/model.md §16), if it is one.
void InsertStationRunRow(Connection& w, std::int64_t seq, const store::NewCalibration& c,
                         const std::string& id, std::int64_t now_us) {
  if (!c.station_run || c.station_id.empty()) return;
  std::optional<std::int64_t> ordinal;
  if (c.quality_passed) {
    const bool production = *c.station_run == store::StationRunKind::kProduction;
    Statement st = w.Prepare(production ? kNewestProductionOrdinal : kNewestStandardOrdinal);
    st.BindText(1, c.station_id);
    if (!production) st.BindText(2, c.serial);
    ordinal = (st.Step() ? st.Int(0) : 0) + 1;
  }
  w.Prepare(kInsertStationRun)
      .Bind(1, seq)
      .BindText(2, c.station_id)
      .BindText(3, store::WireName(*c.station_run))
      .BindText(4, c.serial)
      .BindText(5, id)
      .Bind(6, std::int64_t{c.quality_passed ? 1 : 0})
      .Bind(7, now_us)
      .BindText(8, rows::EncodeMonitored(c.monitored))
      .BindOptional(9, ordinal)
      .Run();
}

}  // namespace

store::Assigned AssignNext(Connection& w, std::string_view serial, bool versioned) {
  store::Assigned assigned;
  assigned.id = RandomHex(16);
  std::int64_t now_us = store::ToUnixMicros(store::Now());
  {
    Statement st = w.Prepare(kLastCreated);
    if (st.Step()) now_us = std::max(now_us, st.Int(0) + 1);
  }
  assigned.created_at = store::FromUnixMicros(now_us);
  if (versioned) {
    Statement st = w.Prepare(kMaxVersion);
    st.BindText(1, serial);
    st.Step();
    assigned.version = (st.IsNull(0) ? 0 : st.Int(0)) + 1;
  }
  return assigned;
}

std::optional<store::EncodedSamples> SqliteStore::EncodeSamples(
    std::string_view bytes, std::string_view content_encoding,
    const std::optional<std::string>& sha256_hex) const {
  return EncodeRaw(bytes, content_encoding, sha256_hex);
}

store::AddCalibrationResult SqliteStore::AddCalibration(
    const store::NewCalibration& calibration, const store::CalibrationRenderer& render,
    const std::optional<store::NewIdempotency>& idempotency) {
  ValidateSerial(calibration.serial);
  ValidateNumbers(calibration);
  const bool accepted = calibration.status == store::CalibrationStatus::kAccepted;
  // The expensive parts (hashing and deflating up to tens of MB) run before the write lock,
  // or ran already while the caller parsed and solved (EncodeSamples).
  EncodedRaw computed;
  const EncodedRaw& raw = EncodedOrNow(calibration, computed);
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Connection& w = *writer_;
  Transaction tx(w, Transaction::Mode::kImmediate);
  store::AddCalibrationResult result;

  if (idempotency) {
    if (auto existing = LoadIdempotency(w, idempotency->scope, idempotency->key)) {
      auto earlier = LoadCalibration(w, existing->calibration_id);
      if (!earlier) {
        throw store::StorageError(ErrorKind::kInternal,
                                  "idempotency record without its calibration", 0);
      }
      tx.Commit();
      result.replayed = true;
      result.calibration = std::move(*earlier);
      result.idempotency = std::move(existing);
      return result;
    }
  }

  const store::Assigned assigned = AssignNext(w, calibration.serial, accepted);
  const std::int64_t now_us = store::ToUnixMicros(assigned.created_at);
  store::RenderedCalibration rendered;
  if (render) rendered = render(calibration, assigned);

  w.Prepare(kInsertSensor).BindText(1, calibration.serial).Bind(2, now_us).Run();
  InsertCalibrationRow(w, calibration, assigned, rendered, now_us);
  const std::int64_t seq = sqlite3_last_insert_rowid(w.handle());
  if (accepted) {
    w.Prepare(kSetCurrent)
        .BindText(1, calibration.serial)
        .Bind(2, *assigned.version)
        .Bind(3, seq)
        .Bind(4, now_us)
        .Run();
  }
  InsertRawRow(w, seq, calibration.samples, raw);
  InsertStationRunRow(w, seq, calibration, assigned.id, now_us);
  if (idempotency) {
    w.Prepare(kInsertIdempotency)
        .BindText(1, idempotency->scope)
        .BindText(2, idempotency->key)
        .BindText(3, idempotency->fingerprint)
        .Bind(4, seq)
        .Bind(5, std::int64_t{idempotency->answer_status})
        .BindText(6, rendered.document)
        .Bind(7, now_us)
        .Run();
  }
  tx.Commit();
  if (checkpointer_) checkpointer_->Request();  // the WAL's new frames, off this request
  result.calibration = StoredCalibration(calibration, assigned, std::move(rendered));
  result.idempotency = StoredIdempotency(idempotency, result.calibration);
  return result;
}

std::optional<CalibrationRecord> SqliteStore::FindCalibration(std::string_view id) {
  ReaderLease c(*this);
  return LoadCalibration(*c, id);
}

std::optional<store::RawSamples> SqliteStore::FindRawSamples(std::string_view calibration_id) {
  ReaderLease c(*this);
  Statement st = c->Prepare(kSelectRaw);
  st.BindText(1, calibration_id);
  if (!st.Step()) return std::nullopt;
  store::RawSamples raw;
  raw.content_type = st.Text(0);
  raw.content_encoding = st.Text(1);
  raw.bytes = DecodeRaw(st.Text(2), st.Blob(5), static_cast<std::size_t>(st.Int(3)), st.Text(4),
                        calibration_id);
  return raw;
}

store::Page<CalibrationRecord> SqliteStore::ListCalibrations(std::string_view serial,
                                                             const store::PageRequest& page) {
  const int size = ValidatePageSize(page.page_size);
  const std::int64_t before = DecodeCalibrationToken(page.page_token);
  store::Page<CalibrationRecord> out;
  ReaderLease c(*this);
  Statement st = c->Prepare(kListCalibrations);
  st.BindText(1, serial).Bind(2, before).Bind(3, std::int64_t{size} + 1);
  std::int64_t last_seq = 0;
  while (st.Step()) {
    if (static_cast<int>(out.items.size()) == size) {
      out.next_page_token = EncodeCalibrationToken(last_seq);
      break;
    }
    out.items.push_back(rows::ReadCalibration(StatementRow{st}));
    last_seq = st.Int(rows::kCalibrationColumnCount);
  }
  return out;
}

std::optional<ParameterSetVersion> SqliteStore::FindCurrentParameters(std::string_view serial) {
  ReaderLease c(*this);
  Statement st = c->Prepare(kSelectCurrent);
  st.BindText(1, serial);
  if (!st.Step()) return std::nullopt;
  return rows::ReadParameterSet(StatementRow{st});
}

std::optional<ParameterSetVersion> SqliteStore::FindParameters(std::string_view serial,
                                                               std::int64_t version) {
  ReaderLease c(*this);
  Statement st = c->Prepare(kSelectVersion);
  st.BindText(1, serial).Bind(2, version);
  if (!st.Step()) return std::nullopt;
  return rows::ReadParameterSet(StatementRow{st});
}

store::Page<ParameterSetVersion> SqliteStore::ListCurrentParameters(
    store::Timestamp updated_since, const store::PageRequest& page) {
  const int size = ValidatePageSize(page.page_size);
  const auto [after_us, after_serial] = DecodeParametersToken(page.page_token);
  store::Page<ParameterSetVersion> out;
  ReaderLease c(*this);
  Statement st = c->Prepare(kListCurrent);
  st.Bind(1, store::ToUnixMicros(updated_since))
      .Bind(2, after_us)
      .BindText(3, after_serial)
      .Bind(4, std::int64_t{size} + 1);
  while (st.Step()) {
    if (static_cast<int>(out.items.size()) == size) {
      const auto& last = out.items.back();
      out.next_page_token =
          EncodeParametersToken(store::ToUnixMicros(last.created_at), last.serial);
      break;
    }
    out.items.push_back(rows::ReadParameterSet(StatementRow{st}));
  }
  return out;
}

std::optional<store::SensorSummary> SqliteStore::FindSensor(std::string_view serial) {
  ReaderLease c(*this);
  Statement st = c->Prepare(kSelectSensor);
  st.BindText(1, serial);
  if (!st.Step()) return std::nullopt;
  return rows::ReadSensorSummary(StatementRow{st});
}

store::Page<store::SensorSummary> SqliteStore::ListSensors(const store::PageRequest& page) {
  const int size = ValidatePageSize(page.page_size);
  const std::string after = DecodeSensorsToken(page.page_token);
  store::Page<store::SensorSummary> out;
  ReaderLease c(*this);
  Statement st = c->Prepare(kListSensors);
  st.BindText(1, after).Bind(2, std::int64_t{size} + 1);
  while (st.Step()) {
    if (static_cast<int>(out.items.size()) == size) {
      out.next_page_token = EncodeSensorsToken(out.items.back().serial);
      break;
    }
    out.items.push_back(rows::ReadSensorSummary(StatementRow{st}));
  }
  return out;
}

std::optional<store::IdempotencyRecord> SqliteStore::FindIdempotency(std::string_view scope,
                                                                     std::string_view key) {
  ReaderLease c(*this);
  return LoadIdempotency(*c, scope, key);
}

}  // namespace magcal::storage
