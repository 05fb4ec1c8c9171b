#pragma once
// The domain workflow of a calibration submission, free of HTTP, JSON and SQL:
// site + reference spec -> reference field (FieldModel, MODEL.md §1.2, §8) ->
// Calibrate (MODEL.md §6, §7). The HTTP layer parses the request into a
// CalibrationJob, calls RunCalibration and stores the result.

#include <map>
#include <optional>
#include <string>

#include "magcal/common/samples.h"
#include "magcal/estimate/calibrate.h"
#include "magcal/geomag/field_model.h"
#include "magcal/model/frames.h"

namespace magcal::service {

/// Where and when the sensor was calibrated.
struct SiteSpec {
  double latitude_deg = 0.0;   ///< geodetic, degrees north
  double longitude_deg = 0.0;  ///< degrees east
  double altitude_m = 0.0;     ///< above the WGS84 ellipsoid, metres
  std::string date;            ///< ISO 8601 date or UTC timestamp
};

/// API.md `reference`: a model, a model plus a measured total intensity, or a
/// fully measured field (no model).
struct ReferenceSpec {
  std::optional<GeomagModelId> model = GeomagModelId::kIgrf14;
  std::optional<double> total_nT;         ///< measured F, nT
  std::optional<double> inclination_deg;  ///< measured I, degrees, positive down
  std::optional<double> declination_deg;  ///< measured D, degrees, positive east
};

/// API.md `turntable.yaw_zero`.
enum class YawZero {
  kMagneticNorth,    ///< yaw 0 points to magnetic north: the fit takes D = 0 (as the paper)
  kGeographicNorth,  ///< yaw 0 points to geographic north: the fit uses the site's D
};

/// The reference field a fit uses, with where it came from.
struct ResolvedReference {
  ReferenceField field;    ///< NSE, nT, as given to Calibrate
  std::string source;      ///< "igrf14" | "igrf13" | "wmm2025" | "measured" | "<model>+total_nT"
  bool total_from_scalar;  ///< F was measured by a scalar magnetometer
  // The same field, NED components and F, I, D (degrees), as used by the fit.
  double north_nT = 0.0;
  double east_nT = 0.0;
  double down_nT = 0.0;
  double total_nT = 0.0;
  double inclination_deg = 0.0;
  double declination_deg = 0.0;
};

/// Computes the reference field. A model is evaluated at the site (errors of the
/// FieldModel keep their kind; their pointers are prefixed with `site_pointer`, e.g.
/// "/site" gives "/site/date"). With kMagneticNorth the declination is set to 0.
/// Throws magcal::Error(kUnprocessable) for a non-finite or non-positive measured F
/// or an inclination outside [-90, 90] (pointers under `reference_pointer`).
ResolvedReference ResolveReference(const FieldModel& field_model, const SiteSpec& site,
                                   const ReferenceSpec& reference, YawZero yaw_zero,
                                   const std::string& site_pointer = "/site",
                                   const std::string& reference_pointer = "/reference");

/// `limits` with the named gate limits replaced (API.md extension "gates"). Names are
/// the Gate::name values: residual_rms, conditioning, parameter_std, coverage,
/// outlier_fraction, gain_bounds, offset_bounds, field_magnitude, field_direction.
/// Throws magcal::Error(kUnprocessable, …, "/gates/<name>") for an unknown name, and
/// for limits that GateLimits::IsValid refuses.
GateLimits ApplyGateOverrides(GateLimits limits, const std::map<std::string, double>& overrides);

/// Everything a submission asks for.
struct CalibrationJob {
  SampleTable table;
  SiteSpec site;
  ReferenceSpec reference;
  YawZero yaw_zero = YawZero::kMagneticNorth;
  Method method = Method::kAuto;
  GateLimits limits;
  /// The sensor's output at zero field per axis, output units, when known:
  /// zero for outputs in field units or counts; unknown for a voltage output
  /// (its offset is then not judged by the offset_bounds gate).
  std::optional<Eigen::Vector3d> nominal_zero;
  /// API.md turntable.angle_sigma_deg and sensor_axes (CalibrationInput).
  std::optional<double> angle_sigma_deg;
  bool right_handed_axes = true;
};

struct CalibrationRun {
  ResolvedReference reference;
  CalibrationOutcome outcome;
  double solve_seconds = 0.0;  ///< wall time of Calibrate()
};

/// ResolveReference, then Calibrate. Throws magcal::Error for unusable input
/// (never for a fit that fails its quality gates: see outcome.quality).
CalibrationRun RunCalibration(const FieldModel& field_model, CalibrationJob job,
                              const std::string& site_pointer = "/site",
                              const std::string& reference_pointer = "/reference");

}  // namespace magcal::service
