#include "magcal/common/linalg.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

namespace magcal {

SymmetricEigen DecomposeSymmetric(const Eigen::MatrixXd& a, bool with_vectors) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(
      a, with_vectors ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
  SymmetricEigen out;
  out.ok = eig.info() == Eigen::Success;
  out.values = eig.eigenvalues();
  if (with_vectors) out.vectors = eig.eigenvectors();
  return out;
}

GeneralEigen DecomposeGeneral(const Eigen::MatrixXd& a) {
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(a);
  GeneralEigen out;
  out.ok = eig.info() == Eigen::Success;
  out.values = eig.eigenvalues();
  out.vectors = eig.eigenvectors();
  return out;
}

Eigen::VectorXd SingularValues(const Eigen::MatrixXd& a) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(a).singularValues();
}

Eigen::MatrixXd SolveSymmetric(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.ldlt().solve(b);
}

}  // namespace magcal
