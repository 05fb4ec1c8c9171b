#pragma once
// Small dense decompositions, compiled once in core/src/common/linalg.cc.
//
// Eigen's eigen-solvers instantiated at fixed sizes (Matrix3d, Matrix4d, 6x6) are
// fully unrolled and inlined into every file that names them: each such file cost
// 30-80 s of compile time (docs/operations.md, "Compile time"). The matrices here are
// small and decomposed a handful of times per calibration, so the dynamic-size
// solvers cost nothing measurable at run time, and this one file pays for them once.
// Results agree with the fixed-size solvers to rounding (the algorithms are the same).

#include <Eigen/Core>

namespace magcal {

/// Eigen-decomposition of a symmetric matrix (only its lower triangle is read):
/// eigenvalues in increasing order, eigenvectors as the columns of `vectors`
/// (empty when not asked for).
struct SymmetricEigen {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  bool ok = false;  // false when the iteration did not converge
};
SymmetricEigen DecomposeSymmetric(const Eigen::MatrixXd& a, bool with_vectors = true);

/// Eigenvalues and eigenvectors of a general real square matrix (unordered, complex).
struct GeneralEigen {
  Eigen::VectorXcd values;
  Eigen::MatrixXcd vectors;
  bool ok = false;
};
GeneralEigen DecomposeGeneral(const Eigen::MatrixXd& a);

/// x solving a·x = b for a symmetric positive (semi-)definite a, by LDLᵀ with pivoting.
Eigen::MatrixXd SolveSymmetric(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

}  // namespace magcal
