// docs/spec/model.md §4: the geometric statements about Ca and Cf, and the combined
// model against the chain evaluated link by link.
#include "magcal/model/error_chain.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "magcal/common/angles.h"
#include "magcal/model/frames.h"

namespace magcal {
namespace {

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return RadToDeg(std::acos(a.dot(b) / (a.norm() * b.norm())));
}

TEST(ErrorChain, MisalignmentIsTheExactRotationDescribedInSection41) {
  for (auto [mu_deg, nu_deg] :
       {std::pair{1.0, -1.5}, std::pair{-7.0, 12.0}, std::pair{30.0, 40.0}}) {
    const double mu = DegToRad(mu_deg), nu = DegToRad(nu_deg);
    const Eigen::Matrix3d ca = MisalignmentMatrix(mu, nu);
    Eigen::Matrix3d printed;
    printed << std::cos(mu) * std::cos(nu), std::sin(mu), -std::cos(mu) * std::sin(nu),
        -std::sin(mu) * std::cos(nu), std::cos(mu), std::sin(mu) * std::sin(nu), std::sin(nu), 0,
        std::cos(nu);
    EXPECT_LT((ca - printed).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((ca * ca.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_NEAR(ca.determinant(), 1.0, 1e-15);
    const Eigen::Vector3d x1 = ca.row(0), y1 = ca.row(1), z1 = ca.row(2);
    // X1 is raised by μ out of OXZ; its projection on OXZ is at ν from X, toward −Z for ν > 0.
    EXPECT_NEAR(RadToDeg(std::asin(x1(1))), mu_deg, 1e-12);
    EXPECT_NEAR(RadToDeg(std::atan2(-x1(2), x1(0))), nu_deg, 1e-12);
    // Z1 lies in OXZ at angle ν from Z (toward +X for ν > 0).
    EXPECT_NEAR(z1(1), 0.0, 1e-16);
    EXPECT_NEAR(RadToDeg(std::atan2(z1(0), z1(2))), nu_deg, 1e-12);
    // Y1 is perpendicular to X1 and Z1, at μ from Y.
    EXPECT_NEAR(y1.dot(x1), 0.0, 1e-15);
    EXPECT_NEAR(y1.dot(z1), 0.0, 1e-15);
    EXPECT_NEAR(AngleDeg(y1, Eigen::Vector3d::UnitY()), std::abs(mu_deg), 1e-9);
  }
}

TEST(ErrorChain, NonOrthogonalityHasTheGeometryAndInterAxisAnglesOfSection42) {
  const double eta = DegToRad(0.5), eps = DegToRad(-0.8), zeta = DegToRad(0.6);
  const Eigen::Matrix3d cf = NonOrthogonalityMatrix(eta, eps, zeta);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(cf.row(i).norm(), 1.0, 1e-15);
  const Eigen::Vector3d x2 = cf.row(0), y2 = cf.row(1), z2 = cf.row(2);
  EXPECT_EQ(y2, Eigen::Vector3d::UnitY());
  EXPECT_NEAR(RadToDeg(std::asin(x2(1))), 0.5, 1e-12);
  EXPECT_NEAR(RadToDeg(std::atan2(-x2(2), x2(0))), -0.8, 1e-12);
  EXPECT_EQ(z2(1), 0.0);
  EXPECT_NEAR(RadToDeg(std::atan2(z2(0), z2(2))), 0.6, 1e-12);
  // ∠(X2,Y2) = 90° − η, cos∠(X2,Z2) = cη sin(ζ − ε), ∠(Y2,Z2) = 90°; §14.2 figures.
  EXPECT_NEAR(AngleDeg(x2, y2), 90.0 - 0.5, 1e-9);
  EXPECT_NEAR(x2.dot(z2), std::cos(eta) * std::sin(zeta - eps), 1e-15);
  EXPECT_NEAR(AngleDeg(y2, z2), 90.0, 1e-12);
  EXPECT_NEAR(AngleDeg(x2, z2), 88.60, 0.005);
}

TEST(ErrorChain, CombinedModelEqualsTheChainEvaluatedLinkByLink) {
  ErrorChain chain;
  chain.gain_V_per_nT = Eigen::Vector3d(4.0e-5, 3.8e-5, 4.2e-5);
  chain.zero_field_V = Eigen::Vector3d(2.50, 2.48, 2.53);
  chain.misalignment = MisalignmentMatrix(DegToRad(1.0), DegToRad(-1.5));
  chain.non_orthogonality = NonOrthogonalityMatrix(DegToRad(0.5), DegToRad(-0.8), DegToRad(0.6));
  chain.soft_iron << 0.02, 0.03, -0.02, 0.03, -0.03, 0.04, -0.02, 0.04, 0.01;
  chain.hard_iron_nT = Eigen::Vector3d(300, -500, 200);
  const SensorModel model = chain.ToModel();
  for (const Eigen::Vector3d& b :
       {Eigen::Vector3d(33972.7, -37939.1, -1350.5), Eigen::Vector3d(-1e4, 2e4, 4e4),
        Eigen::Vector3d(0.0, 0.0, 0.0)}) {
    EXPECT_LT((model.Predict(b) - chain.Output(b)).cwiseAbs().maxCoeff(), 1e-14);
  }
  // V90 and hard iron only ever appear as a sum (docs/spec/model.md §4.5).
  EXPECT_LT((model.offset - chain.Output(Eigen::Vector3d::Zero())).norm(), 1e-15);
}

TEST(SensorModel, StagedParametersSplitAndRebuildTheMatrix) {
  SensorModel m;
  m.matrix << 4.07525, 0.22784, 0.08637, 0.04640, 3.68338, 0.15155, -0.15126, 0.16674, 4.24283;
  m.offset = Eigen::Vector3d(2.5, 2.4, 2.6);
  const StagedParameters p = StagedParameters::FromModel(m);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.unit_rows.row(i).norm(), 1.0, 1e-15);
  EXPECT_LT((p.ToModel().matrix - m.matrix).cwiseAbs().maxCoeff(), 1e-14);
  const Compensator comp(m);
  const Eigen::Vector3d b(1.0, -2.0, 0.5);
  EXPECT_LT((comp.Apply(m.Predict(b)) - b).norm(), 1e-14);
}

}  // namespace
}  // namespace magcal
