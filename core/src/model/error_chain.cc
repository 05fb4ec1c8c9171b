#include "magcal/model/error_chain.h"

#include <cmath>

#include "magcal/model/frames.h"

namespace magcal {

Eigen::Matrix3d MisalignmentMatrix(double mu_rad, double nu_rad) {
  return RotZ(mu_rad) * RotY(nu_rad);
}

Eigen::Matrix3d NonOrthogonalityMatrix(double eta_rad, double epsilon_rad, double zeta_rad) {
  const double ce = std::cos(eta_rad), se = std::sin(eta_rad);
  const double cp = std::cos(epsilon_rad), sp = std::sin(epsilon_rad);
  const double cz = std::cos(zeta_rad), sz = std::sin(zeta_rad);
  Eigen::Matrix3d cf;
  cf << ce * cp, se, -ce * sp, 0.0, 1.0, 0.0, sz, 0.0, cz;
  return cf;
}

SensorModel ErrorChain::ToModel() const {
  const Eigen::Matrix3d sensor = gain_V_per_nT.asDiagonal() * non_orthogonality * misalignment;
  return {sensor * (Eigen::Matrix3d::Identity() + soft_iron), sensor * hard_iron_nT + zero_field_V};
}

Eigen::Vector3d ErrorChain::Output(const Eigen::Vector3d& b_body_nT) const {
  const Eigen::Vector3d carrier = b_body_nT + soft_iron * b_body_nT + hard_iron_nT;
  const Eigen::Vector3d misaligned = misalignment * carrier;
  const Eigen::Vector3d axes = non_orthogonality * misaligned;
  return gain_V_per_nT.cwiseProduct(axes) + zero_field_V;
}

}  // namespace magcal
