#pragma once
// Roll angle from the compensated field and the evaluation metrics of
// docs/spec/model.md §9: field-magnitude error and roll error on a chosen set of
// samples (normally the held-out repetition), for any model — the
// calibrated one ("after") or one of the two "before" conversions.

#include <Eigen/Core>
#include <cstddef>
#include <optional>

#include "magcal/common/samples.h"
#include "magcal/model/frames.h"
#include "magcal/model/sensor_model.h"

namespace magcal::calib {

/// Roll (radians, in (−π, π]) from the compensated body field B̂ (nT), given
/// yaw β and pitch α (radians) and the reference field b (docs/spec/model.md §9):
///
///   γ̂ = atan2(BZ0·B̂y − BY0·B̂z, BY0·B̂y + BZ0·B̂z)
///
/// with BY0, BZ0 the zero-roll components of §2.2. Ill-conditioned when the
/// nose is parallel to the field (BY0² + BZ0² → 0).
double RollFromCompensated(const Eigen::Vector3d& b_body_nT, double yaw_rad, double pitch_rad,
                           const ReferenceField& reference);

/// Root-mean-square, largest absolute value and 95th percentile of |error| of an
/// error sequence: the one error-statistics type of magcal (the wire's
/// wire::ErrorFigures is its JSON shape, without the count).
struct ErrorStats {
  double rms = 0.0;
  double max = 0.0;           ///< max |error|
  std::optional<double> p95;  ///< absent where the sequence was not kept (ErrorAccumulator)
  std::size_t count = 0;
};

/// Accumulates ErrorStats one value at a time.
class ErrorAccumulator {
 public:
  void Add(double error) {
    sum_sq_ += error * error;
    const double a = error < 0.0 ? -error : error;
    if (a > max_abs_) max_abs_ = a;
    ++count_;
  }
  [[nodiscard]] ErrorStats Stats() const;

 private:
  double sum_sq_ = 0.0;
  double max_abs_ = 0.0;
  std::size_t count_ = 0;
};

/// Which samples to evaluate on. docs/spec/model.md §14's held-out figures are computed
/// on the static points (steps 3–4) of repetition 2; see
/// docs/paper-reproduction.md for why.
struct EvaluationSelection {
  SegmentRole role = SegmentRole::kValidate;
  /// Only segments of this kind; nullopt = every kind.
  std::optional<SegmentKind> kind = SegmentKind::kStatic;
};

/// Field-magnitude error ΔF = |B̂_b| − F (nT) and roll error
/// Δγ = wrap(γ̂ − γ) (degrees) over the selected samples, γ and the attitude
/// taken from the table (commanded / encoder angles), F = |reference|.
struct Evaluation {
  ErrorStats field_nT;
  ErrorStats roll_deg;
};

/// Evaluates `model` (B̂_b = M⁻¹(V − c)) on the selected samples. Throws
/// magcal::Error(kUnprocessable) when the table has no attitudes, when no
/// sample is selected, or when the model matrix is singular.
Evaluation Evaluate(const SampleTable& table, const SensorModel& model,
                    const ReferenceField& reference, const EvaluationSelection& selection = {});

/// "Before", nominal (docs/spec/model.md §9 (1)): B_i = (V_i − zero_V)/L_nom,i, i.e.
/// M = diag(L_nom), c = zero_V (2.5 V on a 0–5 V output).
SensorModel NominalConversion(const Eigen::Vector3d& nominal_gain_V_per_nT, double zero_V = 2.5);

/// "Before", per-axis (docs/spec/model.md §9 (2)): B_i = (V_i − ĉ_i)/L̂_i with the
/// estimated offsets and row norms, no cross-axis terms: M = diag(|m̂_i|), c = ĉ.
SensorModel PerAxisConversion(const SensorModel& estimated);

}  // namespace magcal::calib
