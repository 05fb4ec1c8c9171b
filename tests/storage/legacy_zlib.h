#pragma once
// Rows as older schemas stored them, for the tests that put such rows into a database by SQL
// and read them back through a store after its migrations: raw samples as magcal wrote them up
// to SQLite schema version 2 / PostgreSQL schema version 1 (codec 'zlib', the body deflated by
// compress2 at level 1, zlib format), and station runs before their series ordinals.

#include <gtest/gtest.h>
#include <zlib.h>

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/store/store.h"

namespace magcal::storage::testing {

/// `bytes` as the old encoder stored them.
inline std::string OldZlib(std::string_view bytes) {
  uLongf len = compressBound(static_cast<uLong>(bytes.size()));
  std::string out(len, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &len,
                reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uLong>(bytes.size()),
                Z_BEST_SPEED) != Z_OK) {
    return {};
  }
  out.resize(len);
  return out;
}

/// Lower-case hex of `bytes`, for X'…' (SQLite) and decode('…', 'hex') (PostgreSQL).
inline std::string Hex(std::string_view bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (const char c : bytes) {
    const auto b = static_cast<unsigned char>(c);
    out.push_back(kDigits[b >> 4]);
    out.push_back(kDigits[b & 15]);
  }
  return out;
}

/// A sensor and a rejected calibration with id `id` (seq assigned by the database) and its
/// raw samples `body` stored the old way, in SQL both dialects accept; `blob` is the
/// dialect's literal of the deflated bytes (X'…' or decode('…', 'hex')).
inline std::string OldCalibrationSql(const std::string& serial, const std::string& id,
                                     std::string_view body, const std::string& sha256_hex,
                                     const std::string& blob) {
  return "INSERT INTO sensors (serial, first_seen_us) VALUES ('" + serial +
         "', 1000000);"
         "INSERT INTO calibrations (id, serial, status, version, created_us, station_id, "
         "method, site_latitude_deg, site_longitude_deg, site_altitude_m, site_date, "
         "ref_source, ref_north_nT, ref_east_nT, ref_down_nT, ref_total_nT, "
         "ref_inclination_deg, ref_declination_deg, unit, m11, m12, m13, m21, m22, m23, m31, "
         "m32, m33, c1, c2, c3, quality_passed, parameter_digest, document) VALUES ('" +
         id + "', '" + serial +
         "', 'rejected', NULL, 1000000, 'line1', 'robust', 30.67, 104.06, 500.0, "
         "'2020-01-01', 'igrf14', 33968.3, -1348.9, 37938.9, 50941.4, 48.138, -2.274, 'V', "
         "1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, false, '', '{}');"
         "INSERT INTO raw_samples (calibration_seq, content_type, content_encoding, codec, "
         "size_bytes, sha256, data) SELECT seq, 'text/csv', '', 'zlib', " +
         std::to_string(body.size()) + ", '" + sha256_hex + "', " + blob +
         " FROM calibrations WHERE id = '" + id + "';";
}

/// One run of a station history as schema versions before the series ordinals (SQLite 4,
/// PostgreSQL 3) stored it.
struct OldStationRun {
  std::string id, station, kind, serial;
  bool passed = false;
  long long created_us = 0;
};

/// Twelve runs of two kinds, two check standards, another station and failed runs between.
inline std::vector<OldStationRun> OldStationHistory() {
  std::vector<OldStationRun> out;
  for (int i = 0; i < 12; ++i) {
    const bool production = i % 3 == 2;
    out.push_back({"old-run-" + std::to_string(i), i == 6 ? "line2-table2" : "line2-table1",
                   production ? "production" : "check_standard",
                   production ? "P-" + std::to_string(i) : (i % 2 ? "CS-2" : "CS-1"), i % 4 != 1,
                   2000000 + 1000LL * i});
  }
  return out;
}

/// Each run's place in its series (0 for none), counted here the plain way.
inline std::vector<long long> SeriesOrdinals(const std::vector<OldStationRun>& runs) {
  std::map<std::string, long long> next;
  std::vector<long long> out;
  for (const auto& r : runs) {
    const std::string series =
        r.station + "/" + r.kind + "/" + (r.kind == "check_standard" ? r.serial : "");
    out.push_back(r.passed ? ++next[series] : 0);
  }
  return out;
}

/// The SQL of `runs` with their calibrations (OldCalibrationSql, a sensor each); `yes` and `no`
/// are the dialect's literals of quality_passed.
inline std::string OldStationHistorySql(const std::vector<OldStationRun>& runs,
                                        const std::string& blob_of_empty, const std::string& yes,
                                        const std::string& no) {
  std::string sql;
  for (const auto& r : runs) {
    sql += OldCalibrationSql("S-" + r.id, r.id, "",
                             "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855",
                             blob_of_empty);
    sql +=
        "INSERT INTO station_runs (calibration_seq, station_id, kind, serial, calibration_id, "
        "quality_passed, created_us, monitored) SELECT seq, '" +
        r.station + "', '" + r.kind + "', '" + r.serial + "', id, " + (r.passed ? yes : no) + ", " +
        std::to_string(r.created_us) + ", 'gain_x=1' FROM calibrations WHERE id = '" + r.id + "';";
  }
  return sql;
}

/// `ordinals` as the tests' SQL reads the column back: in time order, '-' for none.
inline std::string OrdinalsText(const std::vector<long long>& ordinals) {
  std::string out;
  for (const long long o : ordinals)
    out += (out.empty() ? "" : ",") + (o ? std::to_string(o) : "-");
  return out;
}

/// After the upgrade: every series of `runs` counted right from every start, and a run stored
/// now continues its series.
inline void ExpectOldHistoryCounted(store::Store& s, const std::vector<OldStationRun>& runs) {
  for (const auto& series : runs) {
    store::StationRunQuery q;
    q.station_id = series.station;
    q.kind = series.kind == "production" ? store::StationRunKind::kProduction
                                         : store::StationRunKind::kCheckStandard;
    if (series.kind == "check_standard") q.serial = series.serial;
    for (const auto& start : runs) {
      q.after = store::FromUnixMicros(start.created_us);
      long long expected = 0;
      for (const auto& r : runs) {
        expected += r.passed && r.station == series.station && r.kind == series.kind &&
                            (q.serial.empty() || r.serial == q.serial) &&
                            r.created_us > start.created_us
                        ? 1
                        : 0;
      }
      EXPECT_EQ(s.CountStationRuns(q), expected)
          << series.kind << " " << q.serial << " after " << start.id;
    }
  }
}

}  // namespace magcal::storage::testing
