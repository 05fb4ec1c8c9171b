#pragma once
// Shared plumbing of the estimators: which rows to fit, and the body-frame
// reference field C(β,α,γ)·b of a sample (docs/spec/model.md §2.2) computed without
// re-evaluating the trigonometry of angles that repeat from one sample to the
// next (a sweep keeps two of its three angles fixed).

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <vector>

#include "magcal/common/samples.h"

namespace magcal {

/// Indices of the rows of `table` whose segment has `role`. Rows naming an
/// unknown segment are skipped (the wire layer rejects them before this).
std::vector<std::size_t> RowsWithRole(const SampleTable& table, SegmentRole role);

/// Throws magcal::Error (kUnprocessable) naming the first row whose output or
/// angles are not finite.
void RequireFinite(const SampleTable& table, std::span<const std::size_t> rows);

/// sin and cos of an angle in degrees, recomputed only when the angle changes.
class CachedSinCos {
 public:
  void Update(double deg);
  [[nodiscard]] double sin() const { return s_; }
  [[nodiscard]] double cos() const { return c_; }

 private:
  double deg_ = 0.0;
  double s_ = 0.0;
  double c_ = 1.0;
  bool valid_ = false;
};

/// B_body = C(β,α,γ) · b for a sequence of samples (b in NSE, nT).
class BodyFieldEvaluator {
 public:
  explicit BodyFieldEvaluator(const Eigen::Vector3d& b_nse_nT) : b_(b_nse_nT) {}
  /// Body-frame field, nT, at the sample's yaw, pitch (+ pitch_zero_deg) and roll.
  Eigen::Vector3d operator()(const Sample& s, double pitch_zero_deg = 0.0);

 private:
  Eigen::Vector3d b_;
  CachedSinCos yaw_, pitch_, roll_;
};

}  // namespace magcal
