#include "magcal/estimate/noise_model.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "robust_residuals.h"

namespace magcal {
namespace {

using detail::MakeSample;
using detail::MakeSweep;
using detail::Params;

/// Medians of χ² with 9 and 3 degrees of freedom.
constexpr double kChi2Median9 = 8.3428;
constexpr double kChi2Median3 = 2.3660;
/// Finite-difference step of the angle Jacobians, radians.
constexpr double kStep = 1e-6;
/// Fewer sweeps than this: σ_angle comes from the static rows.
constexpr std::size_t kMinSweepsForAngleSigma = 8;

Params ParamsOf(const ScatterModel& m) {
  const double f = m.b_nse_nT.norm();
  double incl = 0.0, decl = 0.0;
  detail::DirectionOf(m.b_nse_nT, &incl, &decl);
  return detail::ParamsFrom(m.model, f, incl, decl, m.pitch_zero_rad);
}

/// d² = rᵀ (I + s² J Jᵀ)⁻¹ r for a residual r (n) and its angle Jacobian J (n × k).
template <int N, int K>
double Mahalanobis(const Eigen::Matrix<double, N, 1>& r, const Eigen::Matrix<double, N, K>& j,
                   double s) {
  if (!(s > 0.0)) return r.squaredNorm();
  // Woodbury: (I + s² J Jᵀ)⁻¹ = I − J (Jᵀ J + I/s²)⁻¹ Jᵀ.
  const Eigen::Matrix<double, K, K> inner =
      j.transpose() * j + Eigen::Matrix<double, K, K>::Identity() / (s * s);
  const Eigen::Matrix<double, K, 1> jr = j.transpose() * r;
  return r.squaredNorm() - jr.dot(inner.ldlt().solve(jr));
}

/// Residual of a sweep and its Jacobian over the sweep's two fixed angles.
struct SweepTerm {
  Eigen::Matrix<double, 9, 1> r;
  Eigen::Matrix<double, 9, 2> j;
};

SweepTerm SweepTermOf(const SweepSummary& w, const Params& p, double inv_sigma) {
  SweepTerm t;
  detail::SweepResidual f = MakeSweep(w, inv_sigma);
  f(p.m, p.c, p.id, p.a0, t.r.data());
  double* fixed[2] = {nullptr, nullptr};
  switch (w.kind) {
    case SegmentKind::kRollSweep:
      fixed[0] = &f.yaw_rad;
      fixed[1] = &f.pitch_rad;
      break;
    case SegmentKind::kYawSweep:
      fixed[0] = &f.pitch_rad;
      fixed[1] = &f.roll_rad;
      break;
    case SegmentKind::kPitchSweep:
    case SegmentKind::kStatic:
      fixed[0] = &f.yaw_rad;
      fixed[1] = &f.roll_rad;
      break;
  }
  for (int a = 0; a < 2; ++a) {
    Eigen::Matrix<double, 9, 1> r2;
    *fixed[a] += kStep;
    f(p.m, p.c, p.id, p.a0, r2.data());
    *fixed[a] -= kStep;
    t.j.col(a) = (r2 - t.r) / kStep;
  }
  return t;
}

struct SampleTerm {
  Eigen::Vector3d r;
  Eigen::Matrix3d j;
};

SampleTerm SampleTermOf(const Sample& s, const Params& p, double inv_sigma) {
  SampleTerm t;
  detail::SampleResidual f = MakeSample(s, inv_sigma);
  f(p.m, p.c, p.id, p.a0, t.r.data());
  double* angles[3] = {&f.yaw_rad, &f.pitch_rad, &f.roll_rad};
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3d r2;
    *angles[a] += kStep;
    f(p.m, p.c, p.id, p.a0, r2.data());
    *angles[a] -= kStep;
    t.j.col(a) = (r2 - t.r) / kStep;
  }
  return t;
}

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

ScatterDistances Distances(const SampleTable& table, const SweepSummaries& summaries,
                           std::span<const std::size_t> rows, const ScatterModel& m) {
  const Params p = ParamsOf(m);
  const double inv_sigma = 1.0 / m.sigma;
  ScatterDistances d;
  d.sweep.reserve(summaries.sweeps.size());
  for (const SweepSummary& w : summaries.sweeps) {
    const SweepTerm t = SweepTermOf(w, p, inv_sigma);
    d.sweep.push_back(Mahalanobis<9, 2>(t.r, t.j, m.angle_sigma_rad));
  }
  d.sample.reserve(rows.size());
  for (const std::size_t i : rows) {
    const SampleTerm t = SampleTermOf(table.rows[i], p, inv_sigma);
    d.sample.push_back(Mahalanobis<3, 3>(t.r, t.j, m.angle_sigma_rad));
  }
  return d;
}

double EstimateAngleSigma(const SampleTable& table, const SweepSummaries& summaries,
                          std::span<const std::size_t> rows, ScatterModel m) {
  const Params p = ParamsOf(m);
  const double inv_sigma = 1.0 / m.sigma;
  const bool sweeps = summaries.sweeps.size() >= kMinSweepsForAngleSigma;
  std::vector<SweepTerm> sw;
  std::vector<SampleTerm> st;
  if (sweeps) {
    for (const SweepSummary& w : summaries.sweeps) sw.push_back(SweepTermOf(w, p, inv_sigma));
  } else {
    for (const std::size_t i : rows) st.push_back(SampleTermOf(table.rows[i], p, inv_sigma));
  }
  if (sw.empty() && st.empty()) return 0.0;
  const double target = sweeps ? kChi2Median9 : kChi2Median3;
  auto median_at = [&](double s) {
    std::vector<double> d2;
    for (const SweepTerm& t : sw) d2.push_back(Mahalanobis<9, 2>(t.r, t.j, s));
    for (const SampleTerm& t : st) d2.push_back(Mahalanobis<3, 3>(t.r, t.j, s));
    return MedianOf(std::move(d2));
  };
  if (median_at(0.0) <= target) return 0.0;
  if (median_at(kMaxAngleSigmaRad) >= target) return kMaxAngleSigmaRad;
  // The median d² falls as s grows: bisect on log s between 1e-4° and the cap.
  double lo = std::log(kMaxAngleSigmaRad * 1e-4), hi = std::log(kMaxAngleSigmaRad);
  if (median_at(std::exp(lo)) <= target) return std::exp(lo);
  for (int k = 0; k < 40; ++k) {
    const double mid = 0.5 * (lo + hi);
    (median_at(std::exp(mid)) > target ? lo : hi) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

void SplitOutliers(std::span<const std::size_t> rows, const std::vector<double>& d2,
                   double threshold, std::vector<std::size_t>* inliers,
                   std::vector<std::size_t>* outliers) {
  const double limit = threshold * threshold;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    auto* to = d2[k] <= limit ? inliers : outliers;
    if (to != nullptr) to->push_back(rows[k]);
  }
}

double CombinedResidualRatio(const ScatterDistances& d, std::size_t parameters) {
  double chi2 = 0.0;
  for (const double x : d.sweep) chi2 += x;
  for (const double x : d.sample) chi2 += x;
  const double dof = 9.0 * static_cast<double>(d.sweep.size()) +
                     3.0 * static_cast<double>(d.sample.size()) - static_cast<double>(parameters);
  return dof > 0.0 ? std::sqrt(chi2 / dof) : 0.0;
}

}  // namespace magcal
