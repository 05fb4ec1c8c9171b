#pragma once
// Ceres cost functions of the robust fit (private to core/src/estimate), the same residuals
// as SampleResidual and SweepResidual (robust_residuals.h) with their Jacobians written out
// by hand: a sample's in closed form, a sweep's in m and c (where it is linear) with only its
// attitude part, which depends on id and a0, through automatic differentiation with Jets of
// 3 instead of 15 derivatives. Most of a robust fit's time was Ceres' Jet<double, 15>
// arithmetic of these residuals. The functors stay the reference
// (tests/core/estimate/robust_costs_test.cc).
// Parameter blocks as in robust_residuals.h: m[9], c[3], id[2], a0[1].

#include <ceres/sized_cost_function.h>

#include "robust_residuals.h"

namespace magcal::detail {

/// One sample at a fixed attitude: 3 residuals.
class SampleCost final : public ceres::SizedCostFunction<3, 9, 3, 2, 1> {
 public:
  explicit SampleCost(const SampleResidual& f);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  SampleResidual f_;
  Eigen::Matrix3d rx_, ry_;  // Rx(roll), Ry(yaw): fixed per sample
};

/// One sweep through its harmonic summary: 9 residuals.
class SweepCost final : public ceres::SizedCostFunction<9, 9, 3, 2, 1> {
 public:
  explicit SweepCost(const SweepResidual& f) : f_(f) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  SweepResidual f_;
};

}  // namespace magcal::detail
