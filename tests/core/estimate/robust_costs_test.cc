// White-box: the robust fit's cost functions (core/src/estimate/robust_costs.h), whose
// Jacobians in m and c are written out, against Ceres' automatic differentiation of the
// reference functors (robust_residuals.h) on random parameters, attitudes and summaries, for
// every segment kind, with all Jacobian blocks asked for and with some left out (Ceres
// leaves out those of constant blocks).

#include "robust_costs.h"

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace magcal::detail {
namespace {

constexpr std::array<int, 4> kBlockSizes = {9, 3, 2, 1};

struct Point {
  std::array<double, 9> m;
  std::array<double, 3> c;
  std::array<double, 2> id;
  std::array<double, 1> a0;
};

Point RandomPoint(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Point p{};
  for (double& x : p.m) x = u(rng);
  for (int i = 0; i < 3; ++i) p.m[static_cast<std::size_t>(4 * i)] += 1.0;  // M·F near I
  for (double& x : p.c) x = 0.05 * u(rng);
  p.id = {1.2 * u(rng), 3.1 * u(rng)};
  p.a0 = {0.1 * u(rng)};
  return p;
}

double Angle(std::mt19937_64& rng) {
  return std::uniform_real_distribution<double>(-3.2, 3.2)(rng);
}

/// Residuals and Jacobians of `cost` at `p`; `wanted[b]` false leaves block b's out.
struct Evaluation {
  std::vector<double> r;
  std::array<std::vector<double>, 4> j;
  bool ok = false;
};

Evaluation Evaluate(const ceres::CostFunction& cost, int residuals, const Point& p,
                    const std::array<bool, 4>& wanted) {
  const double* parameters[4] = {p.m.data(), p.c.data(), p.id.data(), p.a0.data()};
  Evaluation e;
  e.r.assign(static_cast<std::size_t>(residuals), 0.0);
  double* jacobians[4] = {nullptr, nullptr, nullptr, nullptr};
  for (std::size_t b = 0; b < 4; ++b) {
    // NaN where the cost must write: an entry it forgets shows.
    e.j[b].assign(static_cast<std::size_t>(residuals * kBlockSizes[b]), std::nan(""));
    if (wanted[b]) jacobians[b] = e.j[b].data();
  }
  e.ok = cost.Evaluate(parameters, e.r.data(), jacobians);
  return e;
}

void ExpectSame(const ceres::CostFunction& ours, const ceres::CostFunction& reference,
                int residuals, const Point& p, const std::string& what) {
  const std::array<std::array<bool, 4>, 3> masks = {
      {{true, true, true, true}, {false, true, false, true}, {true, false, true, false}}};
  for (const auto& wanted : masks) {
    const Evaluation a = Evaluate(ours, residuals, p, wanted);
    const Evaluation b = Evaluate(reference, residuals, p, wanted);
    ASSERT_TRUE(a.ok && b.ok) << what;
    for (std::size_t k = 0; k < a.r.size(); ++k) {
      EXPECT_NEAR(a.r[k], b.r[k], 1e-12 * (1.0 + std::abs(b.r[k]))) << what << " residual " << k;
    }
    for (std::size_t blk = 0; blk < 4; ++blk) {
      if (!wanted[blk]) continue;
      for (std::size_t k = 0; k < a.j[blk].size(); ++k) {
        EXPECT_NEAR(a.j[blk][k], b.j[blk][k], 1e-12 * (1.0 + std::abs(b.j[blk][k])))
            << what << " Jacobian block " << blk << " entry " << k;
      }
    }
  }
}

TEST(RobustCosts, SampleCostMatchesAutomaticDifferentiation) {
  std::mt19937_64 rng(20261222);
  for (int trial = 0; trial < 200; ++trial) {
    SampleResidual f{Angle(rng), Angle(rng), Angle(rng), Eigen::Vector3d::Random(), 3.0 + trial};
    const SampleCost ours(f);
    const ceres::AutoDiffCostFunction<SampleResidual, 3, 9, 3, 2, 1> reference(
        new SampleResidual(f));
    ExpectSame(ours, reference, 3, RandomPoint(rng), "sample trial " + std::to_string(trial));
  }
}

TEST(RobustCosts, SweepCostMatchesAutomaticDifferentiationForEveryKind) {
  std::mt19937_64 rng(122262);
  for (const SegmentKind kind : {SegmentKind::kRollSweep, SegmentKind::kYawSweep,
                                 SegmentKind::kPitchSweep, SegmentKind::kStatic}) {
    for (int trial = 0; trial < 100; ++trial) {
      // An upper-triangular R, as the summary's Cholesky factor of the Gram matrix is.
      Eigen::Matrix3d r = Eigen::Matrix3d::Random().triangularView<Eigen::Upper>();
      r.diagonal() = r.diagonal().cwiseAbs() + Eigen::Vector3d::Constant(0.5);
      SweepResidual f{kind, Angle(rng), Angle(rng), Angle(rng), Eigen::Matrix3d::Random(),
                      r,    2.0 + trial};
      const SweepCost ours(f);
      const ceres::AutoDiffCostFunction<SweepResidual, 9, 9, 3, 2, 1> reference(
          new SweepResidual(f));
      ExpectSame(ours, reference, 9, RandomPoint(rng),
                 std::string(ToString(kind)) + " trial " + std::to_string(trial));
    }
  }
}

}  // namespace
}  // namespace magcal::detail
