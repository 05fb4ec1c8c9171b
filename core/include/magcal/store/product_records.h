#pragma once
// The records of products (docs/spec/api.md §11, docs/spec/model.md §17): installations of a
// sensor in a host, built on one factory calibration, and acceptance checks ("as found") of a
// sensor's or a product's set. Plain values, immutable once written; the API renders the
// documents, the store keeps the columns it queries on.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "magcal/store/records.h"

namespace magcal::store {

/// An installation to be written: the host (S, h) fitted on top of the factory set of
/// `sensor_serial` version `factory_version` (calibration `factory_calibration_id`), and the
/// effective set M = M_f·S, c = c_f + M_f·h it gives.
struct NewInstallation {
  std::string product_serial;  ///< [A-Za-z0-9._-]{1,64}
  std::string sensor_serial;
  std::string factory_calibration_id;
  std::int64_t factory_version = 0;
  CalibrationStatus status = CalibrationStatus::kRejected;
  std::string station_id;
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();
  Eigen::Vector3d hard_iron_nT = Eigen::Vector3d::Zero();
  ParameterSet effective;
  RawSamples samples;  ///< the installation's body, byte for byte
};

/// A stored installation. `version` is the product's effective-set version (none if rejected).
struct InstallationRecord {
  std::string id;
  std::string product_serial;
  std::optional<std::int64_t> version;
  Timestamp created_at;
  std::string sensor_serial;
  std::string factory_calibration_id;
  std::int64_t factory_version = 0;
  CalibrationStatus status = CalibrationStatus::kRejected;
  std::string station_id;
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();
  Eigen::Vector3d hard_iron_nT = Eigen::Vector3d::Zero();
  ParameterSet effective;
  std::string parameter_digest;  ///< "sha256:…" of the effective set ("" if rejected)
  std::string document;          ///< the installation resource as rendered by the API
};

/// Called inside the write transaction (see CalibrationRenderer).
using InstallationRenderer =
    std::function<RenderedCalibration(const NewInstallation&, const Assigned&)>;

/// Whose set an acceptance check judged.
enum class CheckSubject { kSensor, kProduct };
/// "sensor" / "product".
std::string_view WireName(CheckSubject subject);

struct NewCheck {
  CheckSubject subject = CheckSubject::kSensor;
  std::string serial;            ///< the sensor's or the product's serial
  std::int64_t set_version = 0;  ///< the version of the set it was compensated with
  bool passed = false;
  std::string station_id;
  RawSamples samples;  ///< the poses as received
};

struct CheckRecord {
  std::string id;
  CheckSubject subject = CheckSubject::kSensor;
  std::string serial;
  std::int64_t set_version = 0;
  bool passed = false;
  Timestamp created_at;
  std::string station_id;
  std::string document;  ///< the check resource as rendered by the API
};

/// Called inside the write transaction with the assigned id and time (version: none);
/// returns the document.
using CheckRenderer = std::function<std::string(const NewCheck&, const Assigned&)>;

/// Upper bound of the installations or checks one listing returns, newest first.
inline constexpr int kMaxProductListing = 1000;

}  // namespace magcal::store
