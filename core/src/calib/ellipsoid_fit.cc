#include "magcal/calib/ellipsoid_fit.h"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "magcal/common/error.h"
#include "magcal/common/linalg.h"

namespace magcal::calib {
namespace {

using Vector10d = Eigen::Matrix<double, 10, 1>;
using Matrix10d = Eigen::Matrix<double, 10, 10>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

[[noreturn]] void RefuseFit(const std::string& what) {
  throw Error(ErrorKind::kUnprocessable, "Ellipsoid fit: " + what);
}

// The constraint matrix of kJ − I² = vᵀ C1 v for k = 4 (docs/spec/model.md §6(c) step 3).
Matrix6d ConstraintMatrix() {
  constexpr double k = 4.0;
  Matrix6d c = Matrix6d::Zero();
  c.topLeftCorner<3, 3>().setConstant(k / 2.0 - 1.0);
  for (int i = 0; i < 3; ++i) c(i, i) = -1.0;
  for (int i = 3; i < 6; ++i) c(i, i) = -k;
  return c;
}

// Mean and rms spread of the points: the fit works on (p − mean)/scale, where
// the quadric's coefficients are all of order one.
struct Normalisation {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double scale = 1.0;
};

Normalisation Normalise(std::span<const Eigen::Vector3d> points) {
  if (points.size() < 10) {
    RefuseFit("needs at least 10 three-axis samples, got " + std::to_string(points.size()) + ".");
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) {
    if (!p.allFinite()) RefuseFit("a sample is not a finite number.");
    mean += p;
  }
  const double n = static_cast<double>(points.size());
  mean /= n;
  double spread = 0.0;
  for (const auto& p : points) spread += (p - mean).squaredNorm();
  const double scale = std::sqrt(spread / n);
  if (!(scale > 0.0) || scale < 1e-12 * (1.0 + mean.norm())) {
    RefuseFit("all samples are (nearly) identical; turn the sensor through several orientations.");
  }
  return {mean, scale};
}

// Scatter matrix of the design rows [x², y², z², 2yz, 2xz, 2xy, 2x, 2y, 2z, 1].
Matrix10d ScatterMatrix(std::span<const Eigen::Vector3d> points, const Normalisation& norm) {
  Matrix10d s = Matrix10d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d x = (p - norm.mean) / norm.scale;
    Vector10d d;
    d << x(0) * x(0), x(1) * x(1), x(2) * x(2), 2 * x(1) * x(2), 2 * x(0) * x(2), 2 * x(0) * x(1),
        2 * x(0), 2 * x(1), 2 * x(2), 1.0;
    s.selfadjointView<Eigen::Lower>().rankUpdate(d);
  }
  s = s.selfadjointView<Eigen::Lower>();
  return s;
}

// The quadric coefficients in normalised coordinates: v1 = (a, b, c, f, g, h)
// under the constraint, v2 = (p, q, r, d) from them (docs/spec/model.md §6(c) steps 2–4).
struct Quadric {
  Vector6d v1 = Vector6d::Zero();
  Eigen::Vector4d v2 = Eigen::Vector4d::Zero();
};

// The eigenvector of C1⁻¹·reduced with vᵀC1v > 0, scaled to vᵀC1v = 1.
Vector6d ConstrainedEigenvector(const Matrix6d& reduced) {
  const Matrix6d c1 = ConstraintMatrix();
  const GeneralEigen eig = DecomposeGeneral(c1.inverse() * reduced);
  // The solution is the eigenvector with vᵀC1v > 0 (C1 has exactly one positive
  // eigenvalue, so in exact arithmetic there is one; with exact data its
  // eigenvalue is 0, hence the selection by the sign of vᵀC1v, not of λ).
  int best = -1;
  double best_lambda = 0.0;
  Vector6d v1 = Vector6d::Zero();
  for (int i = 0; i < 6; ++i) {
    const Vector6d v = eig.vectors.col(i).real();
    const double g = v.dot(c1 * v);
    const double lambda = eig.values(i).real();
    if (!(g > 0.0) || std::abs(eig.values(i).imag()) > 1e-9 * (1.0 + std::abs(lambda))) {
      continue;
    }
    if (best < 0 || lambda > best_lambda) {
      best = i;
      best_lambda = lambda;
      v1 = v / std::sqrt(g);
    }
  }
  if (best < 0) {
    RefuseFit(
        "no quadric satisfies the ellipsoid constraint; the samples do not lie on an "
        "ellipsoid (check for a saturated axis or a stuck channel).");
  }
  return v1;
}

Quadric SolveQuadric(const Matrix10d& s) {
  const Matrix6d s11 = s.topLeftCorner<6, 6>();
  const Eigen::Matrix<double, 6, 4> s12 = s.topRightCorner<6, 4>();
  const Eigen::Matrix4d s22 = s.bottomRightCorner<4, 4>();

  const Eigen::VectorXd s22_eig = DecomposeSymmetric(s22, /*with_vectors=*/false).values;
  if (s22_eig(0) <= 1e-10 * s22_eig(3)) {
    RefuseFit(
        "the samples lie (nearly) in one plane, which fixes no ellipsoid; add orientations "
        "about a second axis.");
  }
  const Eigen::Matrix<double, 4, 6> s22_inv_s12t = SolveSymmetric(s22, s12.transpose());
  Matrix6d reduced = s11 - s12 * s22_inv_s12t;
  reduced = 0.5 * (reduced + reduced.transpose()).eval();

  Quadric quadric;
  quadric.v1 = ConstrainedEigenvector(reduced);
  quadric.v2 = -s22_inv_s12t * quadric.v1;
  return quadric;
}

// Centre and shape of the quadric in normalised coordinates, and the
// eigenvalues of the shape (ascending); refuses a quadric that is no ellipsoid.
struct NormalisedEllipsoid {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d shape = Eigen::Matrix3d::Identity();
  Eigen::Vector3d shape_eigenvalues = Eigen::Vector3d::Ones();
};

NormalisedEllipsoid EllipsoidOf(const Quadric& quadric) {
  const Vector6d& v1 = quadric.v1;
  Eigen::Matrix3d q;
  q << v1(0), v1(5), v1(4), v1(5), v1(1), v1(3), v1(4), v1(3), v1(2);
  const Eigen::Vector3d u = quadric.v2.head<3>();
  const double d = quadric.v2(3);
  const Eigen::FullPivLU<Eigen::Matrix3d> q_lu(q);
  if (!q_lu.isInvertible()) RefuseFit("the fitted quadric has no centre (it is not an ellipsoid).");
  const Eigen::Vector3d centre_n = -q_lu.solve(u);
  const double rhs = centre_n.dot(q * centre_n) - d;
  Eigen::Matrix3d shape_n = q / rhs;
  shape_n = 0.5 * (shape_n + shape_n.transpose()).eval();
  const Eigen::VectorXd shape_eig = DecomposeSymmetric(shape_n, /*with_vectors=*/false).values;
  if (!std::isfinite(rhs) || !(shape_eig(0) > 0.0)) {
    RefuseFit(
        "the best-fitting quadric is not an ellipsoid (a hyperboloid or cylinder); the "
        "samples do not cover enough orientations or are dominated by disturbances.");
  }
  return {centre_n, shape_n, shape_eig};
}

// rms over the points of sqrt((x − o)ᵀ A (x − o)) − 1 of the fit in input units.
double RmsRadialResidual(std::span<const Eigen::Vector3d> points, const EllipsoidFit& fit) {
  double sum_sq = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector3d x = p - fit.centre;
    const double r = std::sqrt(std::max(0.0, x.dot(fit.shape * x))) - 1.0;
    sum_sq += r * r;
  }
  return std::sqrt(sum_sq / static_cast<double>(points.size()));
}

}  // namespace

EllipsoidFit FitEllipsoid(std::span<const Eigen::Vector3d> points) {
  const Normalisation norm = Normalise(points);
  const Quadric quadric = SolveQuadric(ScatterMatrix(points, norm));
  const NormalisedEllipsoid e = EllipsoidOf(quadric);

  // Back to input units.
  const double scale = norm.scale;
  EllipsoidFit fit;
  fit.normalisation_mean = norm.mean;
  fit.normalisation_scale = scale;
  fit.normalised_coefficients << quadric.v1, quadric.v2;
  fit.centre = norm.mean + scale * e.centre;
  fit.shape = e.shape / (scale * scale);
  const Eigen::Vector3d eigenvalues = e.shape_eigenvalues / (scale * scale);
  for (int i = 0; i < 3; ++i) fit.radii(i) = 1.0 / std::sqrt(eigenvalues(2 - i));
  fit.rms_radial_residual = RmsRadialResidual(points, fit);
  if (!(fit.rms_radial_residual <= kMaxRadialResidual)) {
    RefuseFit("the samples do not lie on an ellipsoid (rms radial residual " +
              std::to_string(static_cast<int>(100.0 * fit.rms_radial_residual)) +
              " %); check for a saturated axis, a stuck channel or a moving magnetic disturbance.");
  }
  return fit;
}

}  // namespace magcal::calib
