#include "magcal/estimate/noise_model.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <optional>

#include "robust_costs.h"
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
/// Rows beyond this d² (5σ in one axis) are left out of a refit step.
constexpr double kRefitSpikeD2 = 25.0;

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

/// The model parameters a refit may move: m[9], c[3], (I, D), the pitch zero.
constexpr int kParams = 15;

/// ∂r/∂p (N × kParams) from the fit's own cost function (robust_costs.h: exact, the
/// residuals are linear in m and c), in the parameter order m, c, (I, D), pitch zero.
template <int N>
Eigen::Matrix<double, N, kParams> ParamJacobian(const ceres::CostFunction& cost, const Params& p) {
  Eigen::Matrix<double, N, 9, Eigen::RowMajor> jm;
  Eigen::Matrix<double, N, 3, Eigen::RowMajor> jc;
  Eigen::Matrix<double, N, 2, Eigen::RowMajor> jid;
  Eigen::Matrix<double, N, 1> ja;
  Eigen::Matrix<double, N, 1> r;
  const double* parameters[4] = {p.m, p.c, p.id, p.a0};
  double* jacobians[4] = {jm.data(), jc.data(), jid.data(), ja.data()};
  cost.Evaluate(parameters, r.data(), jacobians);
  Eigen::Matrix<double, N, kParams> a;
  a << jm, jc, jid, ja;
  return a;
}

using Normal = Eigen::Matrix<double, kParams, kParams>;

/// n += sign · Y Yᵀ on the lower triangle only (Y: kParams × k), the only part the refit's
/// LDLT reads. A plain loop: Eigen's rankUpdate and lazy products go through general kernels
/// that cost more than the arithmetic for a 15 × 3 operand.
template <typename Derived>
void AddLowerGram(const Eigen::MatrixBase<Derived>& y, double sign, Normal* n) {
  for (int c = 0; c < kParams; ++c) {
    for (int r = c; r < kParams; ++r) {
      double sum = 0.0;
      for (Eigen::Index k = 0; k < y.cols(); ++k) sum += y(r, k) * y(c, k);
      (*n)(r, c) += sign * sum;
    }
  }
}

/// Residual of a sweep, its Jacobian over the sweep's two fixed angles and
/// (for a refit) over the parameters.
struct SweepTerm {
  Eigen::Matrix<double, 9, 1> r;
  Eigen::Matrix<double, 9, 2> j;
  Eigen::Matrix<double, 9, kParams> a;
};

SweepTerm SweepTermOf(const SweepSummary& w, const Params& p, double inv_sigma, bool refit) {
  SweepTerm t;
  detail::SweepResidual f = MakeSweep(w, inv_sigma);
  f(p.m, p.c, p.id, p.a0, t.r.data());
  if (refit) t.a = ParamJacobian<9>(detail::SweepCost(f), p);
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
  Eigen::Matrix<double, 3, kParams> a;
};

SampleTerm SampleTermOf(const Sample& s, const Params& p, double inv_sigma, bool refit) {
  SampleTerm t;
  detail::SampleResidual f = MakeSample(s, inv_sigma);
  f(p.m, p.c, p.id, p.a0, t.r.data());
  if (refit) t.a = ParamJacobian<3>(detail::SampleCost(f), p);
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

/// What a refit step needs of one term (N residuals, K erring angles), so
/// that each trial σ_angle costs a K × K solve and a rank-K update:
/// Aᵀ Σ⁻¹ A = AᵀA − (AᵀJ) G⁻¹ (JᵀA) and Aᵀ Σ⁻¹ r = Aᵀr − (AᵀJ) G⁻¹ (Jᵀr),
/// G = JᵀJ + I/s² (Woodbury).
template <int K>
struct Projection {
  Eigen::Matrix<double, kParams, K> atj;
  Eigen::Matrix<double, K, K> jtj;
  Eigen::Matrix<double, K, 1> jtr;
  double rtr = 0.0;
};

template <int N, int K>
Projection<K> ProjectionOf(const Eigen::Matrix<double, N, 1>& r,
                           const Eigen::Matrix<double, N, K>& j,
                           const Eigen::Matrix<double, N, kParams>& a) {
  Projection<K> p;
  p.atj.noalias() = a.transpose().lazyProduct(j);
  p.jtj.noalias() = j.transpose().lazyProduct(j);
  p.jtr.noalias() = j.transpose().lazyProduct(r);
  p.rtr = r.squaredNorm();
  return p;
}

/// The residuals of every sweep and row of a run under one model, with what
/// a refit needs.
struct Terms {
  std::vector<SweepTerm> sweeps;
  std::vector<SampleTerm> samples;
  std::vector<Projection<2>> sweep_projections;   ///< refit only
  std::vector<Projection<3>> sample_projections;  ///< refit only
  Normal ata = Normal::Zero();  ///< Σ AᵀA, the lower triangle only (AddLowerGram)
  Eigen::Matrix<double, kParams, 1> atr = Eigen::Matrix<double, kParams, 1>::Zero();
  bool refit = false;
  int params = 14;  ///< refitted parameters: 14, or 15 with the pitch zero
};

Terms TermsOf(const SampleTable& table, const SweepSummaries& summaries,
              std::span<const std::size_t> rows, const ScatterModel& m, bool with_sweeps,
              bool with_rows) {
  const Params p = ParamsOf(m);
  const double inv_sigma = 1.0 / m.sigma;
  Terms t;
  t.refit = m.refit;
  t.params = m.refit_pitch_zero ? 15 : 14;
  // A refit moves the parameters by all the data, whichever part is measured.
  if (with_sweeps || m.refit) {
    t.sweeps.reserve(summaries.sweeps.size());
    for (const SweepSummary& w : summaries.sweeps)
      t.sweeps.push_back(SweepTermOf(w, p, inv_sigma, m.refit));
  }
  if (with_rows || m.refit) {
    t.samples.reserve(rows.size());
    for (const std::size_t i : rows)
      t.samples.push_back(SampleTermOf(table.rows[i], p, inv_sigma, m.refit));
  }
  if (m.refit) {
    for (const SweepTerm& w : t.sweeps) {
      t.sweep_projections.push_back(ProjectionOf<9, 2>(w.r, w.j, w.a));
      AddLowerGram(w.a.transpose(), 1.0, &t.ata);
      t.atr.noalias() += w.a.transpose().lazyProduct(w.r);
    }
    for (const SampleTerm& x : t.samples) {
      t.sample_projections.push_back(ProjectionOf<3, 3>(x.r, x.j, x.a));
      AddLowerGram(x.a.transpose(), 1.0, &t.ata);
      t.atr.noalias() += x.a.transpose().lazyProduct(x.r);
    }
  }
  return t;
}

/// One term's angle part at s > 0: G = JᵀJ + I/s² = L Lᵀ (positive definite), and the
/// term's d² = rᵀ Σ⁻¹ r = rᵀr − |L⁻¹ Jᵀr|² before the step.
template <int K>
struct AngleSolve {
  Eigen::LLT<Eigen::Matrix<double, K, K>> g;
  Eigen::Matrix<double, K, 1> z;  // L⁻¹ Jᵀr
  double d2 = 0.0;

  AngleSolve(const Projection<K>& p, double s)
      : g(p.jtj + Eigen::Matrix<double, K, K>::Identity() / (s * s)), z(g.matrixL().solve(p.jtr)) {
    d2 = p.rtr - z.squaredNorm();
  }
  /// n −= (AᵀJ) G⁻¹ (JᵀA) = Y Yᵀ (the lower triangle only) and b −= (AᵀJ) G⁻¹ (Jᵀr) = Y z,
  /// Y = (AᵀJ) L⁻ᵀ: a rank-K update instead of a full kParams × kParams product.
  void Subtract(const Projection<K>& p, Normal* n, Eigen::Matrix<double, kParams, 1>* b) const {
    const Eigen::Matrix<double, kParams, K> y =
        g.matrixL().solve(p.atj.transpose()).transpose();  // (L⁻¹ (AᵀJ)ᵀ)ᵀ
    AddLowerGram(y, -1.0, n);
    b->noalias() -= y * z;
  }
};

/// The linearised generalised-least-squares step δ of the refitted
/// parameters under σ_angle = s (zero without a refit, or if the normal
/// matrix is singular).
Eigen::Matrix<double, kParams, 1> RefitStep(const Terms& t, double s) {
  using Rhs = Eigen::Matrix<double, kParams, 1>;
  Rhs delta = Rhs::Zero();
  if (!t.refit) return delta;
  Normal n = t.ata;
  Rhs b = t.atr;
  if (s > 0.0) {
    for (const Projection<2>& p : t.sweep_projections) AngleSolve<2>(p, s).Subtract(p, &n, &b);
  }
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const Projection<3>& p = t.sample_projections[i];
    const std::optional<AngleSolve<3>> angles =
        s > 0.0 ? std::optional<AngleSolve<3>>(std::in_place, p, s) : std::nullopt;
    if ((angles ? angles->d2 : p.rtr) > kRefitSpikeD2) {
      // A spike must not steer the step (the fit's own loss discounts it).
      const SampleTerm& x = t.samples[i];
      AddLowerGram(x.a.transpose(), -1.0, &n);
      b.noalias() -= x.a.transpose().lazyProduct(x.r);
    } else if (angles) {
      angles->Subtract(p, &n, &b);
    }
  }
  const int k = t.params;
  // Only n's lower triangle is kept up to date (AddLowerGram); LDLT reads no other.
  const Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> ldlt(n.topLeftCorner(k, k));
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return delta;
  const Eigen::VectorXd d = ldlt.solve(b.head(k));
  if (!d.allFinite()) return delta;
  delta.head(k) = d;
  return delta;
}

/// d² of the measured sweeps and rows after the refit step at s.
ScatterDistances DistancesAt(const Terms& t, double s, bool sweeps, bool rows) {
  const Eigen::Matrix<double, kParams, 1> delta = RefitStep(t, s);
  ScatterDistances d;
  if (sweeps) {
    d.sweep.reserve(t.sweeps.size());
    for (const SweepTerm& w : t.sweeps) {
      const Eigen::Matrix<double, 9, 1> r = t.refit ? (w.r - w.a.lazyProduct(delta)).eval() : w.r;
      d.sweep.push_back(Mahalanobis<9, 2>(r, w.j, s));
    }
  }
  if (rows) {
    d.sample.reserve(t.samples.size());
    for (const SampleTerm& x : t.samples) {
      const Eigen::Vector3d r = t.refit ? (x.r - x.a.lazyProduct(delta)).eval() : x.r;
      d.sample.push_back(Mahalanobis<3, 3>(r, x.j, s));
    }
  }
  return d;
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
  const Terms t = TermsOf(table, summaries, rows, m, true, true);
  return DistancesAt(t, m.angle_sigma_rad, true, true);
}

double EstimateAngleSigma(const SampleTable& table, const SweepSummaries& summaries,
                          std::span<const std::size_t> rows, ScatterModel m) {
  const bool sweeps = summaries.sweeps.size() >= kMinSweepsForAngleSigma;
  const Terms t = TermsOf(table, summaries, rows, m, sweeps, !sweeps);
  if (t.sweeps.empty() && t.samples.empty()) return 0.0;
  double target = sweeps ? kChi2Median9 : kChi2Median3;
  if (t.refit) {
    // The refit takes `params` of the data's degrees of freedom.
    const double dof =
        9.0 * static_cast<double>(t.sweeps.size()) + 3.0 * static_cast<double>(t.samples.size());
    if (dof > 2.0 * t.params) target *= 1.0 - t.params / dof;
  }
  auto median_at = [&](double s) {
    const ScatterDistances d = DistancesAt(t, s, sweeps, !sweeps);
    return MedianOf(sweeps ? d.sweep : d.sample);
  };
  if (median_at(0.0) <= target) return 0.0;
  if (median_at(kMaxAngleSigmaRad) >= target) return kMaxAngleSigmaRad;
  // The median d² falls as s grows: bisect on log s between 1e-4 of the cap
  // and the cap (16 halvings of the 9.2-wide log interval: s to 1.4e-4 of
  // itself, far below the estimate's own sampling error).
  double lo = std::log(kMaxAngleSigmaRad * 1e-4), hi = std::log(kMaxAngleSigmaRad);
  if (median_at(std::exp(lo)) <= target) return std::exp(lo);
  for (int k = 0; k < 16; ++k) {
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
