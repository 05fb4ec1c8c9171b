#include "robust_costs.h"

#include <ceres/jet.h>

#include <algorithm>
#include <cmath>

namespace magcal::detail {
namespace {

/// A Jet over (incl, decl, a0), the three attitude parameters.
using AttitudeJet = ceres::Jet<double, 3>;

void AttitudeJets(const double* id, const double* a0, AttitudeJet* incl, AttitudeJet* decl,
                  AttitudeJet* pitch_zero) {
  *incl = AttitudeJet(id[0], 0);
  *decl = AttitudeJet(id[1], 1);
  *pitch_zero = AttitudeJet(a0[0], 2);
}

}  // namespace

SampleCost::SampleCost(const SampleResidual& f)
    : f_(f), rx_(RotX(f.roll_rad)), ry_(RotY(f.yaw_rad)) {}

// b = Rx(γ) Rz(α + a0) Ry(β) u(I, D), u = (cos I cos D, −sin I, cos I sin D) (NSE), and
// r_i = (v_i − Σ_j m_ij b_j − c_i) s, s = 1/σ:
//   ∂r_i/∂m_ij = −s b_j,  ∂r_i/∂c_i = −s,  ∂r_i/∂θ = −s Σ_j m_ij ∂b_j/∂θ  (θ = I, D, a0).
// Rx and Ry are fixed per sample and made once; every derivative is in closed form.
bool SampleCost::Evaluate(double const* const* parameters, double* residuals,
                          double** jacobians) const {
  const double* m = parameters[0];
  const double* c = parameters[1];
  const double incl = parameters[2][0], decl = parameters[2][1];
  const double ci = std::cos(incl), si = std::sin(incl);
  const double cd = std::cos(decl), sd = std::sin(decl);
  const Eigen::Vector3d y = ry_ * Eigen::Vector3d(ci * cd, -si, ci * sd);
  const double alpha = f_.pitch_rad + parameters[3][0];
  const Eigen::Matrix3d rz = RotZ(alpha);
  const Eigen::Vector3d b = rx_ * (rz * y);
  const double s = f_.inv_sigma;
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> mm(m);
  const Eigen::Vector3d pred = mm * b + Eigen::Vector3d(c[0], c[1], c[2]);
  for (int i = 0; i < 3; ++i) residuals[i] = (f_.v(i) - pred(i)) * s;
  if (jacobians == nullptr) return true;
  if (double* jm = jacobians[0]) {  // 3 × 9, row-major
    std::fill(jm, jm + 27, 0.0);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) jm[9 * i + 3 * i + j] = -s * b(j);
    }
  }
  if (double* jc = jacobians[1]) {  // 3 × 3
    std::fill(jc, jc + 9, 0.0);
    for (int i = 0; i < 3; ++i) jc[3 * i + i] = -s;
  }
  if (double* jid = jacobians[2]) {  // 3 × 2
    const Eigen::Matrix3d chain = -s * mm * rx_ * rz * ry_;
    const Eigen::Vector3d di = chain * Eigen::Vector3d(-si * cd, -ci, -si * sd);
    const Eigen::Vector3d dd = chain * Eigen::Vector3d(-ci * sd, 0.0, ci * cd);
    for (int i = 0; i < 3; ++i) {
      jid[2 * i] = di(i);
      jid[2 * i + 1] = dd(i);
    }
  }
  if (double* ja = jacobians[3]) {  // 3 × 1
    const double ca = std::cos(alpha), sa = std::sin(alpha);
    Eigen::Matrix3d drz;  // ∂Rz/∂α
    drz << -sa, ca, 0.0, -ca, -sa, 0.0, 0.0, 0.0, 0.0;
    const Eigen::Vector3d da = -s * (mm * (rx_ * (drz * y)));
    for (int i = 0; i < 3; ++i) ja[i] = da(i);
  }
  return true;
}

// Axis i: p_l = m_i·k_l (+ c_i for l = 0), e = a_i − p, r_{3i+j} = s Σ_l R_jl e_l:
//   ∂r_{3i+j}/∂m_iq = −s Σ_l R_jl k_l(q),  ∂r_{3i+j}/∂c_i = −s R_j0,
//   ∂r_{3i+j}/∂θ = −s Σ_l R_jl m_i·∂k_l/∂θ.
bool SweepCost::Evaluate(double const* const* parameters, double* residuals,
                         double** jacobians) const {
  const double* m = parameters[0];
  const double* c = parameters[1];
  AttitudeJet incl, decl, pitch_zero;
  AttitudeJets(parameters[2], parameters[3], &incl, &decl, &pitch_zero);
  Vec3<AttitudeJet> k[3];
  f_.Harmonics(incl, decl, pitch_zero, k);
  Eigen::Matrix3d kv;                 // column l: k_l
  Eigen::Matrix<double, 3, 3> dk[3];  // dk[θ] column l: ∂k_l/∂θ
  for (int l = 0; l < 3; ++l) {
    for (int q = 0; q < 3; ++q) {
      kv(q, l) = k[l](q).a;
      for (int t = 0; t < 3; ++t) dk[t](q, l) = k[l](q).v(t);
    }
  }
  const Eigen::Matrix3d& r = f_.sqrt_gram;
  const double s = f_.inv_sigma;
  const Eigen::Matrix3d rk = -s * r * kv.transpose();  // (j, q): −s Σ_l R_jl k_l(q)
  if (jacobians != nullptr && jacobians[0] != nullptr)
    std::fill(jacobians[0], jacobians[0] + 81, 0.0);
  if (jacobians != nullptr && jacobians[1] != nullptr)
    std::fill(jacobians[1], jacobians[1] + 27, 0.0);
  for (int i = 0; i < 3; ++i) {
    const Eigen::RowVector3d mi(m[3 * i], m[3 * i + 1], m[3 * i + 2]);
    Eigen::Vector3d p = (mi * kv).transpose();
    p(0) += c[i];
    const Eigen::Vector3d w = s * (r * (f_.coefficients.row(i).transpose() - p));
    for (int j = 0; j < 3; ++j) residuals[3 * i + j] = w(j);
    if (jacobians == nullptr) continue;
    if (double* jm = jacobians[0]) {  // 9 × 9, row-major
      for (int j = 0; j < 3; ++j) {
        for (int q = 0; q < 3; ++q) jm[9 * (3 * i + j) + 3 * i + q] = rk(j, q);
      }
    }
    if (double* jc = jacobians[1]) {  // 9 × 3
      for (int j = 0; j < 3; ++j) jc[3 * (3 * i + j) + i] = -s * r(j, 0);
    }
    Eigen::Vector3d dp[3];  // dp[θ](l) = m_i·∂k_l/∂θ
    for (int t = 0; t < 3; ++t) dp[t] = (mi * dk[t]).transpose();
    for (int j = 0; j < 3; ++j) {
      if (double* jid = jacobians[2]) {  // 9 × 2
        jid[2 * (3 * i + j)] = -s * r.row(j).dot(dp[0]);
        jid[2 * (3 * i + j) + 1] = -s * r.row(j).dot(dp[1]);
      }
      if (double* ja = jacobians[3]) ja[3 * i + j] = -s * r.row(j).dot(dp[2]);  // 9 × 1
    }
  }
  return true;
}

}  // namespace magcal::detail
