// docs/spec/model.md §12 item 1: C(β,α,γ)·b against the explicit formulas of §2.2, the
// paper-convention closed forms, the sweep axes of §2.3 and the §1.4 bridge.
#include "magcal/model/frames.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <numbers>

#include "magcal/common/angles.h"

namespace magcal {
namespace {

constexpr double kPi = std::numbers::pi;

const ReferenceField& Chengdu() {
  static const ReferenceField f = ReferenceField::FromNed(33972.7, -1350.5, 37939.1);
  return f;
}

struct Attitude {
  double yaw, pitch, roll;  // radians
};

std::vector<Attitude> Attitudes() {
  std::vector<Attitude> out;
  for (double y : {-170.0, -45.0, 0.0, 5.0, 95.0, 181.0, 355.0})
    for (double p : {-80.0, -30.0, 0.0, 20.0, 30.0, 89.0})
      for (double r : {-120.0, 0.0, 35.0, 130.0, 270.0})
        out.push_back({DegToRad(y), DegToRad(p), DegToRad(r)});
  return out;
}

TEST(Frames, NavToBodyMatchesThePrintedMatrix) {
  for (const Attitude& a : Attitudes()) {
    const double cb = std::cos(a.yaw), sb = std::sin(a.yaw), ca = std::cos(a.pitch),
                 sa = std::sin(a.pitch), cg = std::cos(a.roll), sg = std::sin(a.roll);
    Eigen::Matrix3d c;
    c << ca * cb, sa, -ca * sb, sg * sb - cg * sa * cb, cg * ca, cg * sa * sb + sg * cb,
        cg * sb + sg * sa * cb, -sg * ca, cg * cb - sg * sa * sb;
    EXPECT_LT((NavToBody(a.yaw, a.pitch, a.roll) - c).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(Frames, BodyFieldEqualsTheExplicitFormulasOfSection22) {
  const Eigen::Vector3d b = Chengdu().nse_nT;
  const double f = b.norm();
  for (const Attitude& a : Attitudes()) {
    const Eigen::Vector3d bb = NavToBody(a.yaw, a.pitch, a.roll) * b;
    const ZeroRollField z = ZeroRollComponents(b, a.yaw, a.pitch);
    const double ca = std::cos(a.pitch), sa = std::sin(a.pitch), cb = std::cos(a.yaw),
                 sb = std::sin(a.yaw);
    EXPECT_NEAR(z.bx0_nT, ca * cb * b(0) + sa * b(1) - ca * sb * b(2), 1e-9);
    EXPECT_NEAR(z.by0_nT, -sa * cb * b(0) + ca * b(1) + sa * sb * b(2), 1e-9);
    EXPECT_NEAR(z.bz0_nT, sb * b(0) + cb * b(2), 1e-9);
    EXPECT_NEAR(bb(0), z.bx0_nT, 1e-9);
    EXPECT_NEAR(bb(1), z.by0_nT * std::cos(a.roll) + z.bz0_nT * std::sin(a.roll), 1e-9);
    EXPECT_NEAR(bb(2), -z.by0_nT * std::sin(a.roll) + z.bz0_nT * std::cos(a.roll), 1e-9);
    // B·A·sin(γ + φ0), B·A·cos(γ + φ0), A = sqrt(1 − (Bx0/B)²).
    const double amp = f * std::sqrt(1.0 - (z.bx0_nT / f) * (z.bx0_nT / f));
    const double phi0 = std::atan2(z.by0_nT, z.bz0_nT);
    EXPECT_NEAR(bb(1), amp * std::sin(a.roll + phi0), 1e-9);
    EXPECT_NEAR(bb(2), amp * std::cos(a.roll + phi0), 1e-9);
    // Paper-convention closed form with I_p = −I, D_p = −D.
    const double ip = -DegToRad(Chengdu().inclination_deg());
    const double dp = -DegToRad(Chengdu().declination_deg());
    EXPECT_NEAR(z.bx0_nT, f * (ca * std::cos(ip) * std::cos(a.yaw - dp) + sa * std::sin(ip)), 1e-9);
  }
}

TEST(Frames, SweepAxesAreFixedInBothFramesWithTheTabulatedProjections) {
  const Eigen::Vector3d b = Chengdu().nse_nT;
  const double f = b.norm();
  for (const Attitude& a : Attitudes()) {
    for (SweepAxis axis : {SweepAxis::kRoll, SweepAxis::kYaw, SweepAxis::kPitch}) {
      const Eigen::Vector3d wn = SweepAxisNav(axis, a.yaw, a.pitch, a.roll);
      const Eigen::Vector3d wb = SweepAxisBody(axis, a.yaw, a.pitch, a.roll);
      for (double swept : {0.0, 1.0, 2.5, -4.0}) {
        Attitude s = a;
        (axis == SweepAxis::kRoll ? s.roll : axis == SweepAxis::kYaw ? s.yaw : s.pitch) = swept;
        EXPECT_LT((NavToBody(s.yaw, s.pitch, s.roll) * wn - wb).cwiseAbs().maxCoeff(), 1e-14);
        // The nav axis must not depend on the swept angle either.
        EXPECT_LT((SweepAxisNav(axis, s.yaw, s.pitch, s.roll) - wn).norm(), 1e-15);
      }
      const ZeroRollField z = ZeroRollComponents(b, a.yaw, a.pitch);
      const double bw = b.dot(wn), cross = b.cross(wn).norm();
      switch (axis) {
        case SweepAxis::kRoll:
          EXPECT_NEAR(bw, z.bx0_nT, 1e-9);
          EXPECT_NEAR(cross, std::sqrt(f * f - z.bx0_nT * z.bx0_nT), 1e-7);
          break;
        case SweepAxis::kYaw:
          EXPECT_NEAR(bw, b(1), 1e-9);
          EXPECT_NEAR(cross, Chengdu().horizontal_nT(), 1e-9);
          break;
        case SweepAxis::kPitch:
          EXPECT_NEAR(bw, z.bz0_nT, 1e-9);
          EXPECT_NEAR(cross, std::sqrt(f * f - z.bz0_nT * z.bz0_nT), 1e-7);
          break;
      }
    }
  }
}

Eigen::Matrix3d R1(double phi) { return RotX(phi); }
Eigen::Matrix3d R2(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix3d r;
  r << c, 0, -s, 0, 1, 0, s, 0, c;
  return r;
}
Eigen::Matrix3d R3(double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  Eigen::Matrix3d r;
  r << c, s, 0, -s, c, 0, 0, 0, 1;
  return r;
}

// The reconstruction's §1.4 printed T·C·Tᵀ = R1(φ)R2(θ)R3(ψ) and "NED = T·NSE". With T as
// defined in §1.2 (b_NSE = T·b_NED) the correct statements are NED = Tᵀ·NSE,
// FRD = Tᵀ·XYZ and hence Tᵀ·C·T = R1(φ)R2(θ)R3(ψ); the printed order fails.
TEST(Frames, BridgeToAerospaceConventionHoldsWithTTransposeOnTheLeft) {
  Eigen::Matrix3d t;
  t << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  for (const Attitude& a : Attitudes()) {
    const Eigen::Matrix3d c = NavToBody(a.yaw, a.pitch, a.roll);
    const Eigen::Matrix3d rhs = R1(a.roll) * R2(a.pitch) * R3(-a.yaw);
    EXPECT_LT((t.transpose() * c * t - rhs).cwiseAbs().maxCoeff(), 1e-14);
  }
  const Eigen::Matrix3d c = NavToBody(0.3, 0.2, 0.7);
  EXPECT_GT((t * c * t.transpose() - R1(0.7) * R2(0.2) * R3(-0.3)).cwiseAbs().maxCoeff(), 0.1)
      << "the reconstruction's §1.4 as printed";
  // FRD = (X, Z, −Y) = Tᵀ·XYZ, and NedToNse is T.
  EXPECT_EQ(t.transpose() * Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 3, -2));
  const Eigen::Vector3d ned(1.0, 2.0, 3.0);
  EXPECT_EQ(NedToNse<double>(ned), t * ned);
  EXPECT_EQ(NseToNed<double>(t * ned), ned);
}

TEST(Frames, ReferenceFieldReportsSection8Angles) {
  EXPECT_NEAR(Chengdu().total_nT(), 50944.5, 0.05);
  // docs/spec/model.md §8 rounds each column to 0.1 nT: hypot(33972.7, 1350.5) = 33999.53, table
  // 33999.6.
  EXPECT_NEAR(Chengdu().horizontal_nT(), 33999.6, 0.1);
  EXPECT_NEAR(Chengdu().inclination_deg(), 48.135, 5e-4);
  EXPECT_NEAR(Chengdu().declination_deg(), -2.276, 5e-4);
  const ReferenceField g = ReferenceField::FromFid(50944.5, 48.135, -2.276);
  EXPECT_LT((g.nse_nT - Chengdu().nse_nT).norm(), 0.5);
  // Positive yaw turns the nose from North toward West (−E).
  EXPECT_LT(NavToBody(0.1, 0.0, 0.0).row(0)(2), 0.0);
  EXPECT_GT(NavToBody(0.0, 0.1, 0.0).row(0)(1), 0.0);  // positive pitch raises the nose
  (void)kPi;
}

}  // namespace
}  // namespace magcal
