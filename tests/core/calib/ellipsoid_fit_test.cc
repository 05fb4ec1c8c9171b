#include "magcal/calib/ellipsoid_fit.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "magcal/common/error.h"
#include "magcal/sim/simulator.h"

namespace magcal::calib {
namespace {

std::vector<Eigen::Vector3d> OnEllipsoid(const Eigen::Matrix3d& m, const Eigen::Vector3d& c,
                                         double f, int n) {
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < n; ++k) {
    // A deterministic spiral over the sphere.
    const double z = -1.0 + (2.0 * k + 1.0) / n;
    const double phi = 2.399963229728653 * k;
    const Eigen::Vector3d u(std::sqrt(1 - z * z) * std::cos(phi),
                            std::sqrt(1 - z * z) * std::sin(phi), z);
    pts.push_back(m * (f * u) + c);
  }
  return pts;
}

TEST(EllipsoidFit, RecoversCentreAndShapeOfAnExactEllipsoid) {
  const SensorModel truth = sim::ErrorProfile{}.Truth();
  const double f = 50944.5;
  const auto pts = OnEllipsoid(truth.matrix, truth.offset, f, 200);
  const EllipsoidFit fit = FitEllipsoid(pts);
  EXPECT_LT((fit.centre - truth.offset).cwiseAbs().maxCoeff(), 1e-10);
  // A = (M Mᵀ)⁻¹ / F².
  const Eigen::Matrix3d a = (truth.matrix * truth.matrix.transpose()).inverse() / (f * f);
  EXPECT_LT(((fit.shape - a).cwiseAbs().maxCoeff()) / a.cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(fit.rms_radial_residual, 1e-10);
  EXPECT_LE(fit.radii(0), fit.radii(1));
  EXPECT_LE(fit.radii(1), fit.radii(2));
  // Semi-axes are F times the singular values of M.
  const Eigen::Vector3d sv = truth.matrix.jacobiSvd().singularValues();
  EXPECT_NEAR(fit.radii(2), f * sv(0), 1e-9);
  EXPECT_NEAR(fit.radii(0), f * sv(2), 1e-9);
}

TEST(EllipsoidFit, CentreOfNoisySamplesIsCloseToTheTruth) {
  const SensorModel truth = sim::ErrorProfile{}.Truth();
  auto pts = OnEllipsoid(truth.matrix, truth.offset, 50944.5, 400);
  std::uint64_t state = 12345;
  auto noise = [&]() {  // ±1 mV uniform, deterministic
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5) * 2e-3;
  };
  for (auto& p : pts) p += Eigen::Vector3d(noise(), noise(), noise());
  const EllipsoidFit fit = FitEllipsoid(pts);
  EXPECT_LT((fit.centre - truth.offset).cwiseAbs().maxCoeff(), 3e-4);
  EXPECT_GT(fit.rms_radial_residual, 1e-5);
  EXPECT_LT(fit.rms_radial_residual, 1e-3);
}

TEST(EllipsoidFit, RefusesTooFewCoplanarOrNonFinitePoints) {
  const SensorModel truth = sim::ErrorProfile{}.Truth();
  auto pts = OnEllipsoid(truth.matrix, truth.offset, 5e4, 9);
  EXPECT_THROW(FitEllipsoid(pts), Error);
  std::vector<Eigen::Vector3d> plane;
  for (int k = 0; k < 50; ++k) plane.emplace_back(std::cos(k * 0.3), std::sin(k * 0.3), 2.0);
  try {
    FitEllipsoid(plane);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    EXPECT_NE(std::string(e.what()).find("plane"), std::string::npos) << e.what();
  }
  pts = OnEllipsoid(truth.matrix, truth.offset, 5e4, 50);
  pts[3](0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(FitEllipsoid(pts), Error);
  std::vector<Eigen::Vector3d> same(20, Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW(FitEllipsoid(same), Error);
}

TEST(EllipsoidFit, RefusesPointsOnAHyperboloid) {
  // x² + y² − z² = 1: a hyperboloid of one sheet.
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 20; ++i) {
    for (double z : {-2.0, -1.0, 0.0, 0.5, 1.5}) {
      const double r = std::sqrt(1.0 + z * z), t = 0.31 * i;
      pts.emplace_back(r * std::cos(t), r * std::sin(t), z);
    }
  }
  try {
    FitEllipsoid(pts);
    FAIL() << "a hyperboloid must be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    EXPECT_NE(std::string(e.what()).find("ellipsoid"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace magcal::calib
