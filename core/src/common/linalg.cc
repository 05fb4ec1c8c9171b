#include "magcal/common/linalg.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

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

Eigen::MatrixXd SolveSymmetric(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.ldlt().solve(b);
}

}  // namespace magcal
