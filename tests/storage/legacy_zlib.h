#pragma once
// Raw-sample rows as magcal wrote them up to SQLite schema version 2 / PostgreSQL schema
// version 1: codec 'zlib', the body deflated by compress2 at level 1 (zlib format). For the
// tests that put such rows into a database by SQL and read them back through a store.

#include <zlib.h>

#include <string>
#include <string_view>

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

}  // namespace magcal::storage::testing
