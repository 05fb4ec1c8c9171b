// The installation calibration (core/include/magcal/estimate/installation.h,
// docs/spec/model.md §17.1–§17.5).
#include "magcal/estimate/installation.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <string>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"
#include "magcal/sim/host.h"
#include "test_support.h"

namespace magcal {
namespace {

using sim::Host;
using sim::PoseRunOptions;

FactorySet ExactFactory(const SensorModel& truth) {
  return {truth, std::nullopt, std::nullopt, 1e-3};
}

InstallationInput Input(const FactorySet& factory, const SensorModel& installed,
                        const PoseRunOptions& o) {
  InstallationInput in;
  in.factory = factory;
  in.table = sim::SimulatePoses(installed, o);
  in.reference = o.true_field;
  return in;
}

const Gate* FindGate(const QualityReport& q, const std::string& name) {
  for (const Gate& g : q.gates) {
    if (g.name == name) return &g;
  }
  return nullptr;
}

TEST(Installation, KnownAttitudesRecoverANoiseFreeHostExactly) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  const Host host = sim::DrawHost({}, 5);
  PoseRunOptions o;
  o.noise_V = 0.0;
  const InstallationOutcome out =
      FitInstallation(Input(ExactFactory(sensor), host.Installed(sensor), o));
  ASSERT_TRUE(out.estimate);
  EXPECT_LT((out.estimate->soft_iron - host.soft_iron).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((out.estimate->hard_iron_nT - host.hard_iron_nT).cwiseAbs().maxCoeff(), 1e-5);
  const SensorModel want = host.Installed(sensor);
  EXPECT_LT((out.estimate->effective.matrix - want.matrix).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((out.estimate->effective.offset - want.offset).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_TRUE(out.quality.passed) << (out.quality.reasons.empty() ? "" : out.quality.reasons[0]);
}

TEST(Installation, AttitudeFreeRecoversTheLeftPolarFactorOfANoiseFreeHost) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  const Host host = sim::DrawHost({}, 6);
  PoseRunOptions o;
  o.noise_V = 0.0;
  o.attitudes_known = false;
  o.poses = 500;
  o.samples_per_pose = 1;
  o.sphere_fraction = 0.6;
  InstallationInput in = Input(ExactFactory(sensor), host.Installed(sensor), o);
  const InstallationOutcome out = FitInstallation(in);
  ASSERT_TRUE(out.estimate);
  EXPECT_TRUE(out.estimate->converged);
  const Eigen::Matrix3d p = LeftPolarFactor(host.soft_iron);
  EXPECT_LT((out.estimate->soft_iron - p).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((out.estimate->hard_iron_nT - host.hard_iron_nT).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((out.estimate->soft_iron - out.estimate->soft_iron.transpose()).norm(), 1e-15);
}

TEST(Installation, APureRotationIsSeenWithAttitudesAndReportedNotObservableWithout) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  Host host;
  host.soft_iron = sim::RotationAbout({0.3, 1.0, -0.2}, 3.0);
  host.hard_iron_nT = {400.0, -200.0, 100.0};
  PoseRunOptions o;
  o.noise_V = 0.0;
  const InstallationOutcome known =
      FitInstallation(Input(ExactFactory(sensor), host.Installed(sensor), o));
  ASSERT_TRUE(known.estimate && known.estimate->rotation_deg);
  EXPECT_NEAR(*known.estimate->rotation_deg, 3.0, 1e-9);
  o.attitudes_known = false;
  o.poses = 600;
  o.samples_per_pose = 1;
  const InstallationOutcome free =
      FitInstallation(Input(ExactFactory(sensor), host.Installed(sensor), o));
  ASSERT_TRUE(free.estimate);
  // Not absorbed: the symmetric S of a pure rotation is I, and the rotation gate says so.
  EXPECT_LT((free.estimate->soft_iron - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  const Gate* rotation = FindGate(free.quality, "rotation");
  ASSERT_NE(rotation, nullptr);
  EXPECT_FALSE(rotation->judged);
  EXPECT_NE(rotation->reason.find("Not observable without attitudes"), std::string::npos);
  EXPECT_FALSE(free.estimate->rotation_deg);
}

TEST(Installation, WithKnownAttitudesTheFactoryUncertaintyCancelsInTheEffectiveSet) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  const Host host = sim::DrawHost({}, 8);
  PoseRunOptions o;
  FactorySet exact = ExactFactory(sensor);
  FactorySet uncertain = exact;
  uncertain.matrix_std = Eigen::Matrix3d::Constant(1e-4 * sensor.matrix.norm());
  uncertain.offset_std = Eigen::Vector3d::Constant(1e-2);
  const auto a = FitInstallation(Input(exact, host.Installed(sensor), o));
  const auto b = FitInstallation(Input(uncertain, host.Installed(sensor), o));
  ASSERT_TRUE(a.estimate && b.estimate);
  // S and h carry the factory's uncertainty, the effective set M_f·S, c_f + M_f·h does not.
  EXPECT_GT(b.estimate->soft_iron_std.maxCoeff(), 2.0 * a.estimate->soft_iron_std.maxCoeff());
  EXPECT_GT(b.estimate->hard_iron_std_nT.maxCoeff(), 2.0 * a.estimate->hard_iron_std_nT.maxCoeff());
  const double scale = a.estimate->effective_covariance.norm();
  EXPECT_LT((a.estimate->effective_covariance - b.estimate->effective_covariance).norm(),
            1e-9 * scale);
}

// The factory sensitivity of the attitude-free fit (∂(S, h)/∂(M_f, c_f), §17.4) against
// refits with one factory entry moved.
TEST(Installation, AttitudeFreeFactorySensitivityMatchesRefits) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  const Host host = sim::DrawHost({}, 10);
  PoseRunOptions o;
  o.noise_V = 0.0;
  o.attitudes_known = false;
  o.poses = 400;
  o.samples_per_pose = 1;
  InstallationInput in = Input(ExactFactory(sensor), host.Installed(sensor), o);
  const double sigma_m = 1e-6 * sensor.matrix.norm();
  in.factory.matrix_std = Eigen::Matrix3d::Zero();
  in.factory.matrix_std->row(1).setConstant(sigma_m);  // only row 1 of M_f is uncertain
  const InstallationOutcome base = FitInstallation(in);
  ASSERT_TRUE(base.estimate);
  Matrix12 by_refit = Matrix12::Zero();
  for (int b = 0; b < 3; ++b) {
    InstallationInput moved = in;
    moved.factory.model.matrix(1, b) += sigma_m;
    const InstallationOutcome m = FitInstallation(moved);
    Vector12 d;
    for (int i = 0; i < 9; ++i)
      d(i) = m.estimate->soft_iron(i / 3, i % 3) - base.estimate->soft_iron(i / 3, i % 3);
    d.tail<3>() = m.estimate->hard_iron_nT - base.estimate->hard_iron_nT;
    by_refit += d * d.transpose();
  }
  // Noise-free, the covariance is the factory part alone: Σ_b g_b g_bᵀ σ².
  EXPECT_LT((base.estimate->covariance - by_refit).norm(), 1e-3 * by_refit.norm());
}

TEST(Installation, ReportedStdOfSAndHMatchesTheSpreadOverUnits) {
  double sum_z2 = 0.0;
  int count = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    const sim::ErrorProfile profile = sim::DrawSensorProfile(seed);
    const FactorySet factory = testing::FactoryCalibration(profile, seed);
    const Host host = sim::DrawHost({}, seed + 1000);
    PoseRunOptions o;
    o.poses = 60;
    o.seed = seed + 2000;
    const InstallationOutcome out =
        FitInstallation(Input(factory, host.Installed(profile.Truth()), o));
    ASSERT_TRUE(out.estimate);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        const double z = (out.estimate->soft_iron(i, j) - host.soft_iron(i, j)) /
                         out.estimate->soft_iron_std(i, j);
        sum_z2 += z * z;
        ++count;
      }
      const double z = (out.estimate->hard_iron_nT(i) - host.hard_iron_nT(i)) /
                       out.estimate->hard_iron_std_nT(i);
      sum_z2 += z * z;
      ++count;
    }
  }
  const double rms_z = std::sqrt(sum_z2 / count);
  EXPECT_GT(rms_z, 0.8);
  EXPECT_LT(rms_z, 1.25);
}

TEST(Installation, SamplesThatCannotSeeTheHostAreRejectedByTheirGate) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  const Host host = sim::DrawHost({}, 11);
  PoseRunOptions o;
  o.poses = 12;
  InstallationInput in = Input(ExactFactory(sensor), host.Installed(sensor), o);
  const InstallationOutcome few = FitInstallation(in);
  EXPECT_FALSE(few.quality.passed);
  ASSERT_NE(FindGate(few.quality, "coverage"), nullptr);
  EXPECT_FALSE(FindGate(few.quality, "coverage")->passed);
  // Attitude-free without a field magnitude: nothing fitted, field_magnitude names it.
  o.attitudes_known = false;
  o.poses = 600;
  in = Input(ExactFactory(sensor), host.Installed(sensor), o);
  in.reference.reset();
  const InstallationOutcome no_field = FitInstallation(in);
  EXPECT_FALSE(no_field.estimate);
  ASSERT_FALSE(no_field.quality.gates.empty());
  EXPECT_EQ(no_field.quality.gates[0].name, "field_magnitude");
  EXPECT_FALSE(no_field.quality.gates[0].passed);
  EXPECT_NE(no_field.quality.reasons[0].find("surveyed total_nT"), std::string::npos);
  // A surveyed F alone is enough.
  in.total_nT = o.true_field.total_nT();
  EXPECT_TRUE(FitInstallation(in).quality.passed);
  // Turned about the vertical only (level poses): the vertical field component never changes,
  // so S's middle column and h_y cannot be told apart; nothing is fitted, conditioning says so.
  InstallationInput level = Input(ExactFactory(sensor), host.Installed(sensor), PoseRunOptions{});
  for (Sample& row : level.table.rows) {
    row.pitch_deg = row.roll_deg = 0.0;
    row.v = host.Installed(sensor).Predict(NavToBody(DegToRad(row.yaw_deg), 0.0, 0.0) *
                                           level.reference->nse_nT);
  }
  const InstallationOutcome flat = FitInstallation(level);
  EXPECT_FALSE(flat.estimate);
  const Gate* conditioning = FindGate(flat.quality, "conditioning");
  ASSERT_NE(conditioning, nullptr);
  EXPECT_FALSE(conditioning->passed);
  EXPECT_NE(conditioning->reason.find("fix no host"), std::string::npos);
}

TEST(Installation, AHostAddingMoreThanTheLimitIsNamed) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  Host host;
  host.hard_iron_nT = {5200.0, 0.0, 0.0};
  PoseRunOptions o;
  InstallationInput in = Input(ExactFactory(sensor), host.Installed(sensor), o);
  in.limits = {};
  const InstallationOutcome out = FitInstallation(in);
  ASSERT_EQ(out.quality.reasons.size(), 1u);
  EXPECT_NE(out.quality.reasons[0].find("its hard iron is over the limit of 5000 nT"),
            std::string::npos)
      << out.quality.reasons[0];
  const Gate* effect = FindGate(out.quality, "installation_effect");
  ASSERT_NE(effect, nullptr);
  EXPECT_NEAR(effect->value, 5200.0, 30.0);
  in.limits.max_installation_effect_nT = 6000.0;
  EXPECT_TRUE(FitInstallation(in).quality.passed);
}

TEST(Installation, EveryGateNameComesFromItsTableInItsOrder) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  const Host host = sim::DrawHost({}, 12);
  for (bool known : {true, false}) {
    PoseRunOptions o;
    o.attitudes_known = known;
    const InstallationOutcome out =
        FitInstallation(Input(ExactFactory(sensor), host.Installed(sensor), o));
    std::size_t last = 0;
    for (std::size_t g = 0; g < out.quality.gates.size(); ++g) {
      const auto* at = std::find(kInstallationGateNames.begin(), kInstallationGateNames.end(),
                                 out.quality.gates[g].name);
      ASSERT_NE(at, kInstallationGateNames.end()) << out.quality.gates[g].name;
      const auto index = static_cast<std::size_t>(at - kInstallationGateNames.begin());
      if (g > 0) {
        EXPECT_GT(index, last);
      }
      last = index;
    }
    // Known attitudes judge every gate but `converged` (no iterations), attitude-free all.
    EXPECT_EQ(out.quality.gates.size(), known ? 7u : 8u);
  }
}

TEST(Installation, UnusableInputThrowsNamingIt) {
  const SensorModel sensor = sim::ErrorProfile{}.Truth();
  PoseRunOptions o;
  InstallationInput in = Input(ExactFactory(sensor), sensor, o);
  InstallationInput bad = in;
  bad.factory.model.matrix.row(2).setZero();
  EXPECT_THROW(FitInstallation(bad), Error);
  bad = in;
  bad.reference.reset();
  try {
    FitInstallation(bad);
    FAIL() << "known attitudes without a site field must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("site field"), std::string::npos);
  }
  bad = in;
  bad.table.rows[3].v(1) = std::nan("");
  EXPECT_THROW(FitInstallation(bad), Error);
  bad = in;
  bad.limits.min_sphere_coverage = 2.0;
  EXPECT_THROW(FitInstallation(bad), Error);
}

}  // namespace
}  // namespace magcal
