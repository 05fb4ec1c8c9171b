#pragma once
// The rows of the product tables (storage/migrations/0007_products.sql), shared by the SQLite
// and PostgreSQL stores: the 12-number text form of a host or a set, argument checks, and the
// row readers (a Row is StatementRow or pg::RowView).

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include "magcal/common/error.h"
#include "magcal/store/product_records.h"
#include "raw_codec.h"
#include "store_rules.h"

namespace magcal::storage::rows {

#define MAGCAL_INSTALLATION_COLUMNS                                                  \
  "id, product_serial, version, created_us, sensor_serial, factory_calibration_id, " \
  "factory_version, status, station_id, host, unit, effective, parameter_digest, document"
#define MAGCAL_INSTALLATION_INSERT_COLUMNS \
  MAGCAL_INSTALLATION_COLUMNS              \
  ", raw_content_type, raw_content_encoding, raw_codec, raw_size_bytes, raw_sha256, raw_data"
#define MAGCAL_CHECK_COLUMNS \
  "id, subject, serial, set_version, passed, created_us, station_id, document"
#define MAGCAL_CHECK_INSERT_COLUMNS \
  MAGCAL_CHECK_COLUMNS              \
  ", raw_content_type, raw_content_encoding, raw_codec, raw_size_bytes, raw_sha256, raw_data"
#define MAGCAL_PRODUCT_RAW_COLUMNS \
  "raw_content_type, raw_content_encoding, raw_codec, raw_size_bytes, raw_sha256, raw_data"

/// A 3×3 matrix row by row, then a 3-vector: 12 numbers as %.17g (exact round trip).
inline std::string EncodeTwelve(const Eigen::Matrix3d& m, const Eigen::Vector3d& v) {
  std::string out;
  char buf[40];
  const auto put = [&](double x) {
    if (!out.empty()) out += ' ';
    const int n = std::snprintf(buf, sizeof buf, "%.17g", x);
    out.append(buf, static_cast<std::size_t>(n));
  };
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) put(m(r, k));
  for (int r = 0; r < 3; ++r) put(v(r));
  return out;
}

inline void DecodeTwelve(std::string_view text, Eigen::Matrix3d& m, Eigen::Vector3d& v) {
  double x[12] = {};
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (double& value : x) {
    while (p < end && *p == ' ') ++p;
    const auto r = std::from_chars(p, end, value);
    if (r.ec != std::errc()) {
      throw store::StorageError(ErrorKind::kInternal, "a stored host or set is not 12 numbers", 0);
    }
    p = r.ptr;
  }
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) m(r, k) = x[3 * r + k];
  for (int r = 0; r < 3; ++r) v(r) = x[9 + r];
}

inline void CheckListing(int limit) {
  if (limit < 1 || limit > store::kMaxProductListing) {
    throw Error(ErrorKind::kInvalidArgument,
                "limit must be 1 … " + std::to_string(store::kMaxProductListing));
  }
}

inline void ValidateInstallation(const store::NewInstallation& i) {
  ValidateSerial(i.product_serial);
  ValidateSerial(i.sensor_serial);
  if (i.factory_version < 1) {
    throw Error(ErrorKind::kInvalidArgument, "factory_version must be 1 or more");
  }
  if (!i.soft_iron.allFinite() || !i.hard_iron_nT.allFinite() ||
      !i.effective.model.matrix.allFinite() || !i.effective.model.offset.allFinite()) {
    throw Error(ErrorKind::kInvalidArgument, "an installation's host and set must be finite");
  }
}

inline void ValidateCheck(const store::NewCheck& c) {
  ValidateSerial(c.serial);
  if (c.set_version < 1) throw Error(ErrorKind::kInvalidArgument, "set_version must be 1 or more");
}

template <typename Row>
store::InstallationRecord ReadInstallation(const Row& row) {
  store::InstallationRecord r;
  r.id = row.Text(0);
  r.product_serial = row.Text(1);
  r.version = row.OptionalInt(2);
  r.created_at = store::FromUnixMicros(row.Int(3));
  r.sensor_serial = row.Text(4);
  r.factory_calibration_id = row.Text(5);
  r.factory_version = row.Int(6);
  r.status = store::CalibrationStatusFromWireName(row.Text(7))
                 .value_or(store::CalibrationStatus::kRejected);
  r.station_id = row.Text(8);
  DecodeTwelve(row.Text(9), r.soft_iron, r.hard_iron_nT);
  r.effective.unit = row.Text(10);
  DecodeTwelve(row.Text(11), r.effective.model.matrix, r.effective.model.offset);
  r.parameter_digest = row.Text(12);
  r.document = row.Text(13);
  return r;
}

template <typename Row>
store::CheckRecord ReadCheck(const Row& row) {
  store::CheckRecord r;
  r.id = row.Text(0);
  r.subject =
      row.Text(1) == "product" ? store::CheckSubject::kProduct : store::CheckSubject::kSensor;
  r.serial = row.Text(2);
  r.set_version = row.Int(3);
  r.passed = row.Bool(4);
  r.created_at = store::FromUnixMicros(row.Int(5));
  r.station_id = row.Text(6);
  r.document = row.Text(7);
  return r;
}

/// The raw body of a product row (columns MAGCAL_PRODUCT_RAW_COLUMNS from `first`).
template <typename Row>
store::RawSamples ReadProductRaw(const Row& row, std::string_view stored, std::string_view id) {
  store::RawSamples raw;
  raw.content_type = row.Text(0);
  raw.content_encoding = row.Text(1);
  raw.bytes = DecodeRaw(row.Text(2), stored, static_cast<std::size_t>(row.Int(3)), row.Text(4), id);
  return raw;
}

/// The record AddInstallation returns.
inline store::InstallationRecord StoredInstallation(const store::NewInstallation& i,
                                                    const store::Assigned& a,
                                                    store::RenderedCalibration&& rendered) {
  store::InstallationRecord r;
  r.id = a.id;
  r.product_serial = i.product_serial;
  r.version = a.version;
  r.created_at = a.created_at;
  r.sensor_serial = i.sensor_serial;
  r.factory_calibration_id = i.factory_calibration_id;
  r.factory_version = i.factory_version;
  r.status = i.status;
  r.station_id = i.station_id;
  r.soft_iron = i.soft_iron;
  r.hard_iron_nT = i.hard_iron_nT;
  r.effective = i.effective;
  r.parameter_digest = std::move(rendered.parameter_digest);
  r.document = std::move(rendered.document);
  return r;
}

inline store::CheckRecord StoredCheck(const store::NewCheck& c, const store::Assigned& a,
                                      std::string&& document) {
  return {a.id,     c.subject,    c.serial,     c.set_version,
          c.passed, a.created_at, c.station_id, std::move(document)};
}

inline Error UnknownFactoryCalibration(std::string_view id) {
  return Error(ErrorKind::kConflict,
               "factory calibration " + std::string(id) + " is not stored; nothing was written");
}

}  // namespace magcal::storage::rows
