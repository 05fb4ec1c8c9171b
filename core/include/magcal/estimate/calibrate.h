#pragma once
// The one calibration entry point the service calls (MODEL.md §6, §7).
//
//   CalibrationOutcome out = Calibrate(input);
//
// `Calibrate` throws magcal::Error (kind kUnprocessable, with a sentence an
// operator can act on) only when the input cannot be used at all: too few
// samples, no attitudes for an attitude method, non-finite values, limits that
// make no sense. A fit that fails a quality gate is NOT an exception: it is an
// outcome with quality.passed == false and one reason sentence per failed gate.
//
// Units: the sample outputs v are in the table's output unit ("output units",
// e.g. V); fields are in nT; angles cross this interface in degrees.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/common/samples.h"
#include "magcal/model/frames.h"
#include "magcal/model/sensor_model.h"

namespace magcal {

/// The estimator (API.md `method`).
enum class Method {
  kPaper,      ///< "paper": the staged method of MODEL.md §6 (needs roll and yaw sweeps)
  kLinear,     ///< "linear": one least-squares solve for all 12 parameters (MODEL.md §7.1)
  kRobust,     ///< "robust": Ceres refinement of M, c, (I, D) with a robust loss (MODEL.md §7.2)
  kEllipsoid,  ///< "ellipsoid": attitude-free Li–Griffiths fit plus refinement (needs no angles)
  kAuto,       ///< "auto": robust when attitudes are known, else ellipsoid
};

/// Wire name: "paper", "linear", "robust", "ellipsoid", "auto".
std::string_view ToString(Method method);
/// Parses a wire name; std::nullopt for anything else.
std::optional<Method> ParseMethod(std::string_view text);
/// kAuto -> kRobust when attitudes are known, else kEllipsoid; others unchanged.
Method ResolveMethod(Method requested, bool attitudes_known);

/// Limits of the quality gates. The defaults are documented in
/// docs/estimators.md; every one may be overridden per request.
struct GateLimits {
  /// "residual_rms": rms of the fit residuals divided by the noise estimate
  /// (dimensionless; 1 = the model explains the data down to the noise).
  double max_residual_ratio = 2.0;
  /// "conditioning": smallest / largest singular value of the estimated M.
  double min_reciprocal_condition = 0.05;
  /// "parameter_std": largest std of an M entry divided by the mean row norm
  /// of M, and largest std of an offset divided by (mean row norm × F)
  /// (dimensionless relative uncertainty).
  double max_relative_parameter_std = 1e-3;
  /// "coverage": fraction of 100 equal-area cells of the unit sphere hit by
  /// the body-frame field direction of the fit samples.
  double min_sphere_coverage = 0.30;
  /// "outlier_fraction": fraction of fit samples rejected or down-weighted as outliers.
  double max_outlier_fraction = 0.05;
  /// "gain_bounds": max_i |L_i / L_nominal,i − 1| when a nominal gain is given,
  /// else max_i L_i / min_i L_i − 1 (L_i = row norms of M).
  double max_gain_deviation = 0.5;
  /// "offset_bounds": max_i |c_i − nominal zero_i| / L_i, the offset as an
  /// equivalent field, nT.
  double max_offset_nT = 60000.0;
  /// "field_magnitude": |F_measured − F_reference|, nT, where F_measured is
  /// inferred from the fitted gains against the nominal gains (only evaluated
  /// when a nominal gain is given).
  double max_field_magnitude_deviation_nT = 5000.0;
  /// "field_direction": angle between the estimated field direction and the
  /// reference direction, degrees (robust method only: it estimates (I, D)).
  double max_field_direction_deviation_deg = 3.0;
  /// "validation": rms of the held-out residuals over what the fit's noise
  /// model predicts for them (sensor noise plus turntable angle scatter;
  /// dimensionless, 1 = the held-out repetition agrees with the fit). 2.5,
  /// not 2: the prediction leaves out the fit's own parameter errors, which
  /// put good runs up to ~2 (docs/estimators.md, verdict quality).
  double max_validation_ratio = 2.5;
  /// "validation_outliers": fraction of held-out samples that are outliers.
  double max_validation_outlier_fraction = 0.05;
  /// "clipping": fraction of all samples (fit and held-out) that sit on a
  /// flat extreme of one output (within 0.001 σ of its largest or smallest
  /// value): a clipped or saturated axis.
  double max_clipped_fraction = 0.002;
  /// "pitch_zero": |turntable pitch zero α0| estimated by the robust fit,
  /// degrees. A good run's is within ±0.022° (200 runs of the verdict family);
  /// an encoder zero 0.5° off reads 0.50°.
  double max_pitch_zero_deg = 0.1;

  /// False (and a sentence in *why) when a limit is non-finite or out of range.
  bool IsValid(std::string* why) const;
};

/// One quality gate: a named check, its value, its limit and (when it fails,
/// and also when it passes) a sentence an operator can act on.
struct Gate {
  std::string name;  ///< residual_rms, conditioning, parameter_std, coverage, ...
  bool passed = true;
  double value = 0.0;
  double limit = 0.0;
  std::string reason;  ///< what the value means and, if failed, what to do
  /// false: the value is reported, not held against the limit (nothing to judge
  /// it by, e.g. offsets without a declared zero-field output); `passed` is then
  /// true so that it never rejects a calibration.
  bool judged = true;
};

struct QualityReport {
  bool passed = true;  ///< every gate passed
  std::vector<Gate> gates;
  std::vector<std::string> reasons;  ///< the reason sentence of each failed gate
};

/// rms and max of |error| over the evaluation samples.
struct ErrorStats {
  double rms = 0.0;
  double max = 0.0;
  double p95 = 0.0;  ///< 95th percentile of |error|
};

/// How the iterative solver of the fit ended (robust and ellipsoid methods).
struct SolverSummary {
  /// Ceres' termination type: "CONVERGENCE", "NO_CONVERGENCE", "FAILURE", ...
  std::string termination;
  int iterations = 0;
  double initial_cost = 0.0;  ///< ½ Σ r² with the loss applied, r in noise sigmas
  double final_cost = 0.0;
  bool converged = false;
};

/// Everything a calibration request carries besides HTTP details.
struct CalibrationInput {
  SampleTable table;         ///< move it in; rows of validate segments are never fitted
  ReferenceField reference;  ///< site field in NSE, nT (model, or measured)
  /// True when reference.total_nT() was measured at the site by a scalar
  /// magnetometer (API.md reference.total_nT). Only then do the |B| figures
  /// test the gain scale: with F from a model, a wrong F silently rescales M
  /// (MODEL.md §7.3) and the sentences say so.
  bool total_from_scalar = false;
  Method method = Method::kAuto;
  GateLimits limits;
  /// Datasheet gain per axis, output units per nT (optional). Used by the
  /// gain_bounds and field_magnitude gates.
  std::optional<Eigen::Vector3d> nominal_gain;
  /// Output at zero field per axis, output units (optional; 0 when absent,
  /// right for counts/nT/µT outputs; pass 2.5 for a 0–5 V analogue output).
  std::optional<Eigen::Vector3d> nominal_zero;
  /// Robust method: also estimate the turntable pitch zero α0 (MODEL.md §7.3:
  /// identifiable), judged by the pitch_zero gate. Held at 0 otherwise, a pitch
  /// encoder zero error is absorbed as angle scatter and passes unseen.
  bool estimate_pitch_zero = true;
  /// Per-setting turntable angle error σ, degrees (API.md
  /// turntable.angle_sigma_deg); absent: estimated from the data.
  std::optional<double> angle_sigma_deg;
  /// The sensor's axes form a right-handed set (API.md sensor_axes; true
  /// unless the station declares a left-handed sensor): det(M) must be > 0.
  bool right_handed_axes = true;
};

struct CalibrationOutcome {
  Method method_used = Method::kRobust;  ///< never kAuto
  SensorModel model;                     ///< V = M · B_body + c
  StagedParameters staged;               ///< L (row norms), unit rows a_ij, c
  /// The reference the fit used (for robust: F of the request, estimated I, D).
  ReferenceField reference_used;
  /// Estimated field direction (robust only), degrees.
  std::optional<double> inclination_deg;
  std::optional<double> declination_deg;
  /// Estimated pitch zero (robust with estimate_pitch_zero only), degrees.
  std::optional<double> pitch_zero_deg;
  /// One standard deviation of each M and c entry (output units per nT,
  /// output units): robust, cluster-robust over the turntable settings
  /// (robust.h); ellipsoid, χ²-scaled; linear, the least-squares covariance;
  /// absent when the method gives none or the covariance is rank deficient.
  std::optional<Eigen::Matrix3d> matrix_std;
  std::optional<Eigen::Vector3d> offset_std;
  /// Noise estimate of one output sample per axis-sample, output units
  /// (robust MAD of model-free sweep residuals, or of the fit residuals).
  double noise_estimate = 0.0;
  /// Per-setting turntable angle error σ of the noise model, degrees, and
  /// whether the request declared it (else it was estimated from the data).
  double angle_sigma_deg = 0.0;
  bool angle_sigma_declared = false;
  /// The iterative solver's end (robust and ellipsoid methods only).
  std::optional<SolverSummary> solver;
  QualityReport quality;
  ErrorStats field_error_before_nT;  ///< per-axis scale and offset (MODEL.md §9 (2))
  ErrorStats field_error_after_nT;
  /// Roll errors need attitudes; absent for attitude-free data.
  std::optional<ErrorStats> roll_error_before_deg;
  std::optional<ErrorStats> roll_error_after_deg;
  std::string evaluated_on;  ///< "validate" or "fit"
  /// Of the evaluation samples, how many the figures cover (inliers) and how
  /// many were left out as outliers (the figures are inlier figures).
  std::size_t evaluation_samples = 0;
  std::size_t evaluation_outliers = 0;
  std::size_t samples_used = 0;       ///< fit samples that entered the estimate
  std::size_t outliers_rejected = 0;  ///< of those, rejected or down-weighted as outliers
};

/// Runs the requested estimator, the metrics and the quality gates.
/// Throws magcal::Error (kUnprocessable) only for unusable input.
CalibrationOutcome Calibrate(const CalibrationInput& input);

}  // namespace magcal
