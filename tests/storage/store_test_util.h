#pragma once
// Helpers shared by the storage tests: scratch directories and calibrations whose
// content is a deterministic function of a seed, so a reader can check that what it
// got back is whole.

#include <string>

#include "magcal/common/digest.h"
#include "magcal/store/store.h"
#include "magcal/testing/temp_dir.h"

namespace magcal::storage::testing {

/// Scratch directories come from the tests' support library.
using magcal::testing::TempDir;

/// A CSV body of `rows` sample rows, different for every seed.
inline std::string SampleCsv(int seed, int rows) {
  std::string csv = "segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz\n";
  for (int i = 0; i < rows; ++i) {
    csv += std::to_string(i % 3) + "," + std::to_string((i * 7 + seed) % 360) + ".0,0.0," +
           std::to_string(i % 360) + ".5," + std::to_string(2.5 + seed * 1e-3) + "," +
           std::to_string(2.2 - i * 1e-6) + "," + std::to_string(seed) + "\n";
  }
  return csv;
}

/// A calibration whose every field derives from `seed`.
inline store::NewCalibration MakeCalibration(const std::string& serial, bool accepted, int seed,
                                             int rows = 20) {
  store::NewCalibration c;
  c.serial = serial;
  c.status = accepted ? store::CalibrationStatus::kAccepted : store::CalibrationStatus::kRejected;
  c.station_id = "line2-table" + std::to_string(seed % 5);
  c.method = Method::kRobust;
  c.site = {30.67, 104.06, 500.0, "2020-01-01"};
  c.reference = {"igrf14", 33968.3, -1348.9, 37938.9, 50941.4, 48.138, -2.274};
  c.parameters.unit = "V";
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) c.parameters.model.matrix(r, k) = seed + 0.1 * r + 0.01 * k;
    c.parameters.model.offset(r) = -seed - 0.5 * r;
  }
  c.quality_passed = accepted;
  c.samples = {"text/csv", "", SampleCsv(seed, rows)};
  return c;
}

/// The document a test renderer writes: it names everything assigned, so a reader can
/// check that document, columns and assignment belong together.
inline std::string ExpectedDocument(const store::NewCalibration& c, const store::Assigned& a) {
  return "{\"id\":\"" + a.id + "\",\"serial\":\"" + c.serial +
         "\",\"version\":" + (a.version ? std::to_string(*a.version) : std::string("null")) +
         ",\"created_us\":" + std::to_string(store::ToUnixMicros(a.created_at)) +
         ",\"m11\":" + std::to_string(c.parameters.model.matrix(0, 0)) + "}";
}

inline store::RenderedCalibration Render(const store::NewCalibration& c, const store::Assigned& a) {
  store::RenderedCalibration r;
  r.document = ExpectedDocument(c, a);
  if (a.version) r.parameter_digest = "sha256:" + Sha256Hex(c.serial + std::to_string(*a.version));
  return r;
}

/// An installation of product "P-<seed % 2>" on `factory`, every field derived from `seed`.
inline store::NewInstallation MakeInstallation(const store::CalibrationRecord& factory,
                                               bool accepted, int seed) {
  store::NewInstallation i;
  i.product_serial = "P-" + std::to_string(seed % 2);
  i.sensor_serial = factory.serial;
  i.factory_calibration_id = factory.id;
  i.factory_version = factory.version.value_or(1);
  i.status = accepted ? store::CalibrationStatus::kAccepted : store::CalibrationStatus::kRejected;
  i.station_id = "line2-table1";
  i.soft_iron(0, 1) = 0.01 + 1e-17 * seed;
  i.hard_iron_nT = Eigen::Vector3d(120.5 * seed, -33.25, 1.0 / 3.0);
  i.effective.unit = "V";
  i.effective.model.matrix = factory.parameters.model.matrix * i.soft_iron;
  i.effective.model.offset = factory.parameters.model.offset + Eigen::Vector3d::Constant(seed);
  i.samples = {"text/csv", "", SampleCsv(seed, 500)};
  return i;
}

}  // namespace magcal::storage::testing
