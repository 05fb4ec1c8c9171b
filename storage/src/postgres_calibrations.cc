// PostgresStore: calibrations, parameter-set versions, raw samples, idempotency records.
// The same queries as sqlite_calibrations.cc in PostgreSQL's dialect; every value is a bound
// parameter.

#include <algorithm>

#include "magcal/common/digest.h"
#include "postgres_store_internal.h"
#include "raw_codec.h"
#include "station_rows.h"
#include "store_rows.h"
#include "store_rules.h"

namespace magcal::storage {
namespace {

using pg::Connection;
using pg::Params;
using pg::Result;
using store::CalibrationRecord;
using store::ParameterSetVersion;

// The column lists and their readers are store_rows.h's; the SQL around them is this dialect's.
constexpr const char* kSelectCalibrationById =
    "SELECT " MAGCAL_CALIBRATION_COLUMNS " FROM calibrations c WHERE c.id = $1";
constexpr const char* kListCalibrations =
    "SELECT " MAGCAL_CALIBRATION_COLUMNS
    ", c.seq FROM calibrations c "
    "WHERE c.serial = $1 AND c.seq < $2 ORDER BY c.seq DESC LIMIT $3";
constexpr const char* kSelectCurrent = MAGCAL_CURRENT_SET_SELECT "WHERE s.serial = $1";
constexpr const char* kSelectVersion = MAGCAL_VERSION_SELECT("$1", "$2");
constexpr const char* kListCurrent = MAGCAL_CURRENT_SET_SELECT
    "WHERE s.current_version IS NOT NULL AND s.updated_us >= $1 "
    "AND (s.updated_us, s.serial) > ($2, $3) ORDER BY s.updated_us, s.serial LIMIT $4";
constexpr const char* kSelectSensor = MAGCAL_SENSOR_SUMMARY "WHERE s.serial = $1";
constexpr const char* kListSensors =
    MAGCAL_SENSOR_SUMMARY "WHERE s.serial > $1 ORDER BY s.serial LIMIT $2";
constexpr const char* kSelectRaw =
    "SELECT r.content_type, r.content_encoding, r.codec, r.size_bytes, r.sha256, r.data "
    "FROM calibrations c JOIN raw_samples r ON r.calibration_seq = c.seq WHERE c.id = $1";
constexpr const char* kSelectIdempotency =
    MAGCAL_IDEMPOTENCY_SELECT "WHERE i.scope = $1 AND i.key = $2";

constexpr const char* kLastCreated = MAGCAL_LAST_CREATED;
constexpr const char* kMaxVersion = MAGCAL_MAX_VERSION("$1");
constexpr const char* kInsertSensor =
    "INSERT INTO sensors (serial, first_seen_us) VALUES ($1, $2) ON CONFLICT (serial) DO NOTHING";
constexpr const char* kInsertCalibration =
    "INSERT INTO calibrations (id, serial, status, version, created_us, station_id, method, "
    "site_latitude_deg, site_longitude_deg, site_altitude_m, site_date, ref_source, "
    "ref_north_nT, ref_east_nT, ref_down_nT, ref_total_nT, ref_inclination_deg, "
    "ref_declination_deg, quality_passed, parameter_digest, document, "
    "unit, m11, m12, m13, m21, m22, m23, m31, m32, m33, c1, c2, c3) VALUES ($1, $2, $3, $4, $5, "
    "$6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22, $23, $24, "
    "$25, $26, $27, $28, $29, $30, $31, $32, $33, $34) RETURNING seq";
constexpr const char* kSetCurrent =
    "UPDATE sensors SET current_version = $2, current_seq = $3, updated_us = $4 "
    "WHERE serial = $1";
constexpr const char* kInsertStationRun =
    "INSERT INTO station_runs (calibration_seq, station_id, kind, serial, calibration_id, "
    "quality_passed, created_us, monitored, series_ordinal) VALUES ($1, $2, $3, $4, $5, $6, $7, "
    "$8, $9)";
constexpr const char* kNewestProductionOrdinal =
    MAGCAL_SERIES_NEWEST(MAGCAL_PRODUCTION_SERIES("$1"));
constexpr const char* kNewestStandardOrdinal =
    MAGCAL_SERIES_NEWEST(MAGCAL_STANDARD_SERIES("$1", "$2"));
constexpr const char* kInsertRaw =
    "INSERT INTO raw_samples (calibration_seq, content_type, content_encoding, codec, "
    "size_bytes, sha256, data) VALUES ($1, $2, $3, $4, $5, $6, $7)";
constexpr const char* kInsertIdempotency =
    "INSERT INTO idempotency (scope, key, fingerprint, calibration_seq, answer_status, "
    "answer_body, created_us) VALUES ($1, $2, $3, $4, $5, $6, $7)";

std::optional<CalibrationRecord> LoadCalibration(Connection& c, std::string_view id) {
  const Result r = c.Exec(kSelectCalibrationById, Params().Text(id), "reading a calibration");
  if (r.Rows() == 0) return std::nullopt;
  return rows::ReadCalibration(pg::RowView{r, 0});
}

std::optional<store::IdempotencyRecord> LoadIdempotency(Connection& c, std::string_view scope,
                                                        std::string_view key) {
  const Result r =
      c.Exec(kSelectIdempotency, Params().Text(scope).Text(key), "reading an idempotency record");
  if (r.Rows() == 0) return std::nullopt;
  return rows::ReadIdempotency(pg::RowView{r, 0});
}

}  // namespace

store::Assigned AssignNext(Connection& w, std::string_view serial, bool versioned) {
  store::Assigned assigned;
  assigned.id = RandomHex(16);
  std::int64_t now_us = store::ToUnixMicros(store::Now());
  if (const Result r = w.Exec(kLastCreated, {}, "reading the last stored time"); r.Rows() > 0) {
    now_us = std::max(now_us, r.Int(0, 0) + 1);
  }
  assigned.created_at = store::FromUnixMicros(now_us);
  if (versioned) {
    const Result r =
        w.Exec(kMaxVersion, Params().Text(serial), "reading the serial's latest version");
    assigned.version = r.OptionalInt(0, 0).value_or(0) + 1;
  }
  return assigned;
}

namespace {

// Inserts the calibration row; returns its seq.
std::int64_t InsertCalibration(Connection& w, const store::NewCalibration& c,
                               const store::Assigned& a, const store::RenderedCalibration& doc) {
  Params p;
  p.Text(a.id).Text(c.serial).Text(store::WireName(c.status)).OptionalInt(a.version);
  p.Int(store::ToUnixMicros(a.created_at)).Text(c.station_id).Text(ToString(c.method));
  p.Real(c.site.latitude_deg).Real(c.site.longitude_deg).Real(c.site.altitude_m);
  p.Text(c.site.date).Text(c.reference.source);
  p.Real(c.reference.north_nT).Real(c.reference.east_nT).Real(c.reference.down_nT);
  p.Real(c.reference.total_nT).Real(c.reference.inclination_deg);
  p.Real(c.reference.declination_deg);
  p.Bool(c.quality_passed).Text(doc.parameter_digest).Text(doc.document).Text(c.parameters.unit);
  rows::ForEachParameter(c.parameters.model, [&p](double v) { p.Real(v); });
  return w.Exec(kInsertCalibration, p, "storing a calibration").Int(0, 0);
}

// Sensor row, calibration, current set, raw samples and idempotency record of one write.
std::int64_t InsertAll(Connection& w, const store::NewCalibration& c, const store::Assigned& a,
                       const store::RenderedCalibration& doc, const EncodedRaw& raw,
                       const std::optional<store::NewIdempotency>& idempotency) {
  const std::int64_t now_us = store::ToUnixMicros(a.created_at);
  w.Exec(kInsertSensor, Params().Text(c.serial).Int(now_us), "storing a sensor");
  const std::int64_t seq = InsertCalibration(w, c, a, doc);
  if (a.version) {
    w.Exec(kSetCurrent, Params().Text(c.serial).Int(*a.version).Int(seq).Int(now_us),
           "updating the sensor's current parameter set");
  }
  const auto& s = c.samples;
  w.Exec(
      kInsertRaw,
      Params()
          .Int(seq)
          .Text(s.content_type)
          .Text(s.content_encoding)
          .Text(CodecOf(raw))
          .Int(static_cast<std::int64_t>(s.bytes.size()))
          .Text(raw.sha256_hex)
          .Bytes(raw.deflated ? std::string_view(raw.deflated_bytes) : std::string_view(s.bytes)),
      "storing raw samples");
  if (c.station_run && !c.station_id.empty()) {
    std::optional<std::int64_t> ordinal;
    if (c.quality_passed) {
      const bool production = *c.station_run == store::StationRunKind::kProduction;
      const Result r =
          production ? w.Exec(kNewestProductionOrdinal, Params().Text(c.station_id),
                              "numbering a station run")
                     : w.Exec(kNewestStandardOrdinal, Params().Text(c.station_id).Text(c.serial),
                              "numbering a station run");
      ordinal = (r.Rows() > 0 ? r.Int(0, 0) : 0) + 1;
    }
    w.Exec(kInsertStationRun,
           Params()
               .Int(seq)
               .Text(c.station_id)
               .Text(store::WireName(*c.station_run))
               .Text(c.serial)
               .Text(a.id)
               .Bool(c.quality_passed)
               .Int(now_us)
               .Text(rows::EncodeMonitored(c.monitored))
               .OptionalInt(ordinal),
           "storing a station run");
  }
  if (idempotency) {
    w.Exec(kInsertIdempotency,
           Params()
               .Text(idempotency->scope)
               .Text(idempotency->key)
               .Text(idempotency->fingerprint)
               .Int(seq)
               .Int(idempotency->answer_status)
               .Text(doc.document)
               .Int(now_us),
           "storing an idempotency record");
  }
  return seq;
}

}  // namespace

std::optional<store::EncodedSamples> PostgresStore::EncodeSamples(
    std::string_view bytes, std::string_view content_encoding,
    const std::optional<std::string>& sha256_hex) const {
  return EncodeRaw(bytes, content_encoding, sha256_hex);
}

store::AddCalibrationResult PostgresStore::AddCalibration(
    const store::NewCalibration& calibration, const store::CalibrationRenderer& render,
    const std::optional<store::NewIdempotency>& idempotency) {
  ValidateSerial(calibration.serial);
  ValidateNumbers(calibration);
  // The expensive parts (hashing and deflating up to tens of MB) run before the write lock,
  // or ran already while the caller parsed and solved (EncodeSamples).
  EncodedRaw computed;
  const EncodedRaw& raw = EncodedOrNow(calibration, computed);
  return Write<store::AddCalibrationResult>([&](Connection& w) {
    store::AddCalibrationResult result;
    if (idempotency) {
      if (auto existing = LoadIdempotency(w, idempotency->scope, idempotency->key)) {
        auto earlier = LoadCalibration(w, existing->calibration_id);
        if (!earlier) {
          throw store::StorageError(ErrorKind::kInternal,
                                    "idempotency record without its calibration", 0);
        }
        result.replayed = true;
        result.calibration = std::move(*earlier);
        result.idempotency = std::move(existing);
        return result;
      }
    }
    const store::Assigned assigned = AssignNext(
        w, calibration.serial, calibration.status == store::CalibrationStatus::kAccepted);
    store::RenderedCalibration rendered;
    if (render) rendered = render(calibration, assigned);
    InsertAll(w, calibration, assigned, rendered, raw, idempotency);

    result.calibration = StoredCalibration(calibration, assigned, std::move(rendered));
    result.idempotency = StoredIdempotency(idempotency, result.calibration);
    return result;
  });
}

std::optional<CalibrationRecord> PostgresStore::FindCalibration(std::string_view id) {
  return Read<std::optional<CalibrationRecord>>(
      [&](Connection& c) { return LoadCalibration(c, id); });
}

std::optional<store::RawSamples> PostgresStore::FindRawSamples(std::string_view calibration_id) {
  return Read<std::optional<store::RawSamples>>(
      [&](Connection& c) -> std::optional<store::RawSamples> {
        const Result r = c.Exec(kSelectRaw, Params().Text(calibration_id), "reading raw samples");
        if (r.Rows() == 0) return std::nullopt;
        store::RawSamples raw;
        raw.content_type = r.Text(0, 0);
        raw.content_encoding = r.Text(0, 1);
        raw.bytes = DecodeRaw(r.Text(0, 2), r.Bytes(0, 5), static_cast<std::size_t>(r.Int(0, 3)),
                              r.Text(0, 4), calibration_id);
        return raw;
      });
}

store::Page<CalibrationRecord> PostgresStore::ListCalibrations(std::string_view serial,
                                                               const store::PageRequest& page) {
  const int size = ValidatePageSize(page.page_size);
  const std::int64_t before = DecodeCalibrationToken(page.page_token);
  return Read<store::Page<CalibrationRecord>>([&](Connection& c) {
    const Result r = c.Exec(kListCalibrations, Params().Text(serial).Int(before).Int(size + 1),
                            "listing calibrations");
    store::Page<CalibrationRecord> out;
    for (int row = 0; row < std::min(r.Rows(), size); ++row) {
      out.items.push_back(rows::ReadCalibration(pg::RowView{r, row}));
    }
    if (r.Rows() > size) {
      out.next_page_token = EncodeCalibrationToken(r.Int(size - 1, rows::kCalibrationColumnCount));
    }
    return out;
  });
}

std::optional<ParameterSetVersion> PostgresStore::FindCurrentParameters(std::string_view serial) {
  return Read<std::optional<ParameterSetVersion>>(
      [&](Connection& c) -> std::optional<ParameterSetVersion> {
        const Result r =
            c.Exec(kSelectCurrent, Params().Text(serial), "reading the current parameter set");
        if (r.Rows() == 0) return std::nullopt;
        return rows::ReadParameterSet(pg::RowView{r, 0});
      });
}

std::optional<ParameterSetVersion> PostgresStore::FindParameters(std::string_view serial,
                                                                 std::int64_t version) {
  return Read<std::optional<ParameterSetVersion>>(
      [&](Connection& c) -> std::optional<ParameterSetVersion> {
        const Result r = c.Exec(kSelectVersion, Params().Text(serial).Int(version),
                                "reading a parameter set version");
        if (r.Rows() == 0) return std::nullopt;
        return rows::ReadParameterSet(pg::RowView{r, 0});
      });
}

store::Page<ParameterSetVersion> PostgresStore::ListCurrentParameters(
    store::Timestamp updated_since, const store::PageRequest& page) {
  const int size = ValidatePageSize(page.page_size);
  const auto [after_us, after_serial] = DecodeParametersToken(page.page_token);
  return Read<store::Page<ParameterSetVersion>>([&](Connection& c) {
    const Result r = c.Exec(kListCurrent,
                            Params()
                                .Int(store::ToUnixMicros(updated_since))
                                .Int(after_us)
                                .Text(after_serial)
                                .Int(size + 1),
                            "listing current parameter sets");
    store::Page<ParameterSetVersion> out;
    for (int row = 0; row < std::min(r.Rows(), size); ++row) {
      out.items.push_back(rows::ReadParameterSet(pg::RowView{r, row}));
    }
    if (r.Rows() > size) {
      const auto& last = out.items.back();
      out.next_page_token =
          EncodeParametersToken(store::ToUnixMicros(last.created_at), last.serial);
    }
    return out;
  });
}

std::optional<store::SensorSummary> PostgresStore::FindSensor(std::string_view serial) {
  return Read<std::optional<store::SensorSummary>>(
      [&](Connection& c) -> std::optional<store::SensorSummary> {
        const Result r = c.Exec(kSelectSensor, Params().Text(serial), "reading a sensor");
        if (r.Rows() == 0) return std::nullopt;
        return rows::ReadSensorSummary(pg::RowView{r, 0});
      });
}

store::Page<store::SensorSummary> PostgresStore::ListSensors(const store::PageRequest& page) {
  const int size = ValidatePageSize(page.page_size);
  const std::string after = DecodeSensorsToken(page.page_token);
  return Read<store::Page<store::SensorSummary>>([&](Connection& c) {
    const Result r = c.Exec(kListSensors, Params().Text(after).Int(size + 1), "listing sensors");
    store::Page<store::SensorSummary> out;
    for (int row = 0; row < std::min(r.Rows(), size); ++row) {
      out.items.push_back(rows::ReadSensorSummary(pg::RowView{r, row}));
    }
    if (r.Rows() > size) out.next_page_token = EncodeSensorsToken(out.items.back().serial);
    return out;
  });
}

std::optional<store::IdempotencyRecord> PostgresStore::FindIdempotency(std::string_view scope,
                                                                       std::string_view key) {
  return Read<std::optional<store::IdempotencyRecord>>(
      [&](Connection& c) { return LoadIdempotency(c, scope, key); });
}

}  // namespace magcal::storage
