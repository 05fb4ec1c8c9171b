#pragma once
// Li & Griffiths (2004) least-squares ellipsoid fit (docs/spec/model.md §6(c)): a
// general quadric
//
//   a x² + b y² + c z² + 2f yz + 2g xz + 2h xy + 2p x + 2q y + 2r z + d = 0
//
// under the constraint kJ − I² = 1 (k = 4; I = a+b+c,
// J = ab+bc+ca − f²−g²−h²), solved as a 6×6 eigenproblem on normalised data.
// Works in any unit; the results are in the unit of the input points.

#include <Eigen/Core>
#include <span>

namespace magcal::calib {

struct EllipsoidFit {
  /// Centre o (input units): −Q⁻¹(p, q, r)ᵀ.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  /// Shape A, symmetric positive definite, with (x − o)ᵀ A (x − o) = 1 on the
  /// fitted surface (input units⁻²). For V = M·B + c on a sphere |B| = F,
  /// A = (M Mᵀ)⁻¹ / F².
  Eigen::Matrix3d shape = Eigen::Matrix3d::Identity();
  /// Semi-axis lengths (input units), ascending.
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();
  /// rms over the points of sqrt((x − o)ᵀ A (x − o)) − 1 (dimensionless
  /// relative radial residual).
  double rms_radial_residual = 0.0;
  /// Quadric coefficients (a, b, c, f, g, h, p, q, r, d) in the normalised
  /// coordinates (x − mean)/scale, scaled to kJ − I² = 1.
  Eigen::Matrix<double, 10, 1> normalised_coefficients = Eigen::Matrix<double, 10, 1>::Zero();
  Eigen::Vector3d normalisation_mean = Eigen::Vector3d::Zero();
  double normalisation_scale = 1.0;
};

/// Largest accepted rms relative radial residual (10 %): sensor noise is ~1e-3.
inline constexpr double kMaxRadialResidual = 0.1;

/// Fits an ellipsoid to at least 10 points. Throws
/// magcal::Error(kUnprocessable) with a sentence naming the problem when the
/// points are too few, not finite, (nearly) coplanar, when the best quadric
/// is not an ellipsoid, or when the points are not near one: the constraint
/// always yields an ellipsoid, so points on another surface are caught by an
/// rms radial residual above kMaxRadialResidual.
EllipsoidFit FitEllipsoid(std::span<const Eigen::Vector3d> points);

}  // namespace magcal::calib
