#pragma once
// The physical error chain of a three-axis magnetometer (docs/spec/model.md §4.1–§4.5)
// and the truth builder that collapses it into the 12-parameter model
//
//   V = Cl · Cf · Ca · (Cr · B_body + h) + V90
//     = M · B_body + c,   M = Cl·Cf·Ca·Cr,   c = Cl·Cf·Ca·h + V90.
//
// Angles are radians here (the simulator's ErrorProfile takes degrees and
// converts them through magcal/common/angles.h).

#include <Eigen/Core>

#include "magcal/model/sensor_model.h"

namespace magcal {

/// Installation misalignment Ca(μ, ν) = Rz(μ)·Ry(ν) (docs/spec/model.md §4.1), exact:
///
///   [[ cμ cν,  sμ, −cμ sν],
///    [−sμ cν,  cμ,  sμ sν],
///    [  sν,     0,   cν  ]]
///
/// Rows are the real axes X1, Y1, Z1 in ideal-frame coordinates. μ > 0 tilts
/// X1 toward +Y; ν > 0 is right-handed about Y (X toward −Z, Z toward +X).
Eigen::Matrix3d MisalignmentMatrix(double mu_rad, double nu_rad);

/// Non-orthogonality Cf(η, ε, ζ) (docs/spec/model.md §4.2): unit rows, not orthogonal,
///
///   [[ cη cε,  sη, −cη sε],
///    [   0,    1,    0   ],
///    [  sζ,    0,   cζ   ]]
///
/// Rows are X2, Y2 (= Y1), Z2 in X1Y1Z1 coordinates. Inter-axis angles:
/// ∠(X2,Y2) = 90° − η, cos∠(X2,Z2) = cη·sin(ζ − ε), ∠(Y2,Z2) = 90°.
Eigen::Matrix3d NonOrthogonalityMatrix(double eta_rad, double epsilon_rad, double zeta_rad);

/// The physical parameters of one sensor mounted in a carrier.
struct ErrorChain {
  /// Cl = diag(L): sensitivity × amplifier gain per axis, output units per nT.
  Eigen::Vector3d gain_V_per_nT = Eigen::Vector3d::Constant(4.0e-5);
  /// V90: output with zero field along each axis, output units.
  Eigen::Vector3d zero_field_V = Eigen::Vector3d::Constant(2.5);
  /// Ca (docs/spec/model.md §4.1), ideal frame -> misaligned frame.
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Identity();
  /// Cf (docs/spec/model.md §4.2), misaligned frame -> sensor axes (unit rows).
  Eigen::Matrix3d non_orthogonality = Eigen::Matrix3d::Identity();
  /// S of the soft-iron matrix Cr = I + S (dimensionless, carrier frame).
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Zero();
  /// h: hard-iron field in the carrier frame, nT.
  Eigen::Vector3d hard_iron_nT = Eigen::Vector3d::Zero();

  /// The combined model: M = Cl·Cf·Ca·(I + S), c = Cl·Cf·Ca·h + V90.
  [[nodiscard]] SensorModel ToModel() const;
  /// The output of the chain evaluated link by link (the numerical twin of
  /// ToModel().Predict(b)): V = Cl·(Cf·(Ca·((I + S)·b + h))) + V90.
  [[nodiscard]] Eigen::Vector3d Output(const Eigen::Vector3d& b_body_nT) const;
};

}  // namespace magcal
