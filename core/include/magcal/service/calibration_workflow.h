#pragma once
// The domain workflow of a calibration submission, free of HTTP, JSON and SQL:
// site + reference spec -> reference field (FieldModel, docs/spec/model.md §1.2, §8) ->
// Calibrate (docs/spec/model.md §6, §7). The HTTP layer parses the request into a
// CalibrationJob, calls RunCalibration and stores the result.

#include <optional>
#include <string>

#include "magcal/common/samples.h"
#include "magcal/estimate/calibrate.h"
#include "magcal/geomag/field_model.h"
#include "magcal/model/frames.h"
#include "magcal/model/site.h"

namespace magcal::service {

/// docs/spec/api.md `reference`: a model, a model plus a measured total intensity, or a
/// fully measured field (no model).
struct ReferenceSpec {
  std::optional<GeomagModelId> model = GeomagModelId::kIgrf14;
  std::optional<double> total_nT;         ///< measured F, nT
  std::optional<double> inclination_deg;  ///< measured I, degrees, positive down
  std::optional<double> declination_deg;  ///< measured D, degrees, positive east
};

/// The reference field a fit uses: as stored and reported (the base: source, NED
/// components, F, I, D), and as given to Calibrate.
struct ResolvedReference : ReferenceFieldUsed {
  ReferenceField field;            ///< NSE, nT, as given to Calibrate
  bool total_from_scalar = false;  ///< F was measured by a scalar magnetometer
};

/// Computes the reference field. A model is evaluated at the site (errors of the
/// FieldModel keep their kind; their pointers are prefixed with `site_pointer`, e.g.
/// "/site" gives "/site/date"). With kMagneticNorth the declination is set to 0.
/// Throws magcal::Error(kUnprocessable) for a non-finite or non-positive measured F
/// or an inclination outside [-90, 90] (pointers under `reference_pointer`).
ResolvedReference ResolveReference(const FieldModel& field_model, const Site& site,
                                   const ReferenceSpec& reference, YawZero yaw_zero,
                                   const std::string& site_pointer = "/site",
                                   const std::string& reference_pointer = "/reference");

/// Everything a submission asks for.
struct CalibrationJob {
  SampleTable table;
  Site site;
  ReferenceSpec reference;
  YawZero yaw_zero = YawZero::kMagneticNorth;
  Method method = Method::kAuto;
  GateLimits limits;
  /// The sensor's output at zero field per axis, output units, when known:
  /// zero for outputs in field units or counts; unknown for a voltage output
  /// (its offset is then not judged by the offset_bounds gate).
  std::optional<Eigen::Vector3d> nominal_zero;
  /// docs/spec/api.md turntable.angle_sigma_deg and sensor_axes (CalibrationInput).
  std::optional<double> angle_sigma_deg;
  bool right_handed_axes = true;
};

struct CalibrationRun {
  ResolvedReference reference;
  CalibrationOutcome outcome;
  double solve_seconds = 0.0;  ///< wall time of Calibrate()
  SampleTable table;           ///< the job's samples, handed back (for the report's figures)
};

/// ResolveReference, then Calibrate. Throws magcal::Error for unusable input
/// (never for a fit that fails its quality gates: see outcome.quality).
CalibrationRun RunCalibration(const FieldModel& field_model, CalibrationJob job,
                              const std::string& site_pointer = "/site",
                              const std::string& reference_pointer = "/reference");

}  // namespace magcal::service
