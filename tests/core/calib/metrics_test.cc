// docs/spec/model.md §9: roll from the compensated field and the evaluation metrics.
#include "magcal/calib/metrics.h"

#include <gtest/gtest.h>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"
#include "magcal/sim/simulator.h"

namespace magcal::calib {
namespace {

TEST(Metrics, RollInversionIsExactAndEqualsTheDifferenceOfAngles) {
  const ReferenceField field = sim::ChengduIgrf2020();
  for (double yaw : {-135.0, 0.0, 45.0, 200.0})
    for (double pitch : {-60.0, 0.0, 20.0, 30.0})
      for (double roll : {-179.0, -90.0, 0.0, 10.0, 130.0, 180.0}) {
        const double y = DegToRad(yaw), p = DegToRad(pitch), r = DegToRad(roll);
        const Eigen::Vector3d b = NavToBody(y, p, r) * field.nse_nT;
        const double g = RollFromCompensated(b, y, p, field);
        EXPECT_NEAR(WrapPi(g - r), 0.0, 1e-12);
        const ZeroRollField z = ZeroRollComponents(field.nse_nT, y, p);
        const double alt = std::atan2(b(1), b(2)) - std::atan2(z.by0_nT, z.bz0_nT);
        EXPECT_NEAR(WrapPi(g - alt), 0.0, 1e-12);
        // Positive roll moves the top toward +Z: roll is right-handed about the nose.
        const Eigen::Vector3d b2 = NavToBody(y, p, r + 1e-3) * field.nse_nT;
        EXPECT_NEAR(WrapPi(RollFromCompensated(b2, y, p, field) - g), 1e-3, 1e-9);
      }
}

TEST(Metrics, ErrorAccumulatorGivesRmsAndMaxAbs) {
  ErrorAccumulator acc;
  for (double e : {3.0, -4.0, 0.0, 1.0}) acc.Add(e);
  const ErrorStats s = acc.Stats();
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(26.0 / 4.0));
  EXPECT_EQ(ErrorAccumulator{}.Stats().rms, 0.0);
}

sim::Simulation SmallNoiseFree() {
  sim::SimulationOptions o = sim::SimulationOptions::NoiseFree();
  o.samples_per_turn = 12;
  o.turns = 1;
  return sim::SimulateProtocol(sim::ErrorProfile{}, o);
}

TEST(Metrics, TrueModelOnNoiseFreeDataHasNoErrorOnAnyKind) {
  const sim::Simulation s = SmallNoiseFree();
  for (auto kind : {std::optional<SegmentKind>{}, std::optional{SegmentKind::kStatic},
                    std::optional{SegmentKind::kRollSweep}}) {
    const Evaluation e = Evaluate(s.table, s.truth, s.true_field, {SegmentRole::kValidate, kind});
    EXPECT_GT(e.field_nT.count, 0u);
    EXPECT_LT(e.field_nT.max, 1e-6);
    EXPECT_LT(e.roll_deg.max, 1e-9);
  }
  EXPECT_EQ(Evaluate(s.table, s.truth, s.true_field).field_nT.count, 288u);
}

TEST(Metrics, AFieldScaleErrorShowsAsMagnitudeErrorButNotRollError) {
  const sim::Simulation s = SmallNoiseFree();
  SensorModel scaled = s.truth;
  scaled.matrix *= 1.01;  // 1 % too sensitive -> |B̂| 1 % low
  const Evaluation e = Evaluate(s.table, scaled, s.true_field);
  EXPECT_NEAR(e.field_nT.max, s.true_field.total_nT() * (1.0 - 1.0 / 1.01), 1e-6);
  EXPECT_NEAR(e.field_nT.rms, e.field_nT.max, 1e-6);
  EXPECT_LT(e.roll_deg.max, 1e-9);
}

TEST(Metrics, BeforeConversionsAreDiagonal) {
  const SensorModel truth = sim::ErrorProfile{}.Truth();
  const SensorModel nominal = NominalConversion(Eigen::Vector3d(4e-5, 3.8e-5, 4.2e-5));
  EXPECT_EQ(nominal.matrix(1, 1), 3.8e-5);
  EXPECT_EQ(nominal.matrix(0, 1), 0.0);
  EXPECT_EQ(nominal.offset, Eigen::Vector3d::Constant(2.5));
  const SensorModel per_axis = PerAxisConversion(truth);
  EXPECT_EQ(per_axis.offset, truth.offset);
  EXPECT_DOUBLE_EQ(per_axis.matrix(2, 2), truth.matrix.row(2).norm());
  EXPECT_EQ(per_axis.matrix(2, 0), 0.0);
}

TEST(Metrics, RefusesTablesWithoutAttitudesEmptySelectionsAndSingularModels) {
  sim::Simulation s = SmallNoiseFree();
  SensorModel singular = s.truth;
  singular.matrix.row(2) = singular.matrix.row(1);
  EXPECT_THROW(Evaluate(s.table, singular, s.true_field), Error);
  EXPECT_THROW(
      Evaluate(s.table, s.truth, s.true_field, {SegmentRole::kFit, SegmentKind::kPitchSweep}),
      Error);
  s.table.attitudes_known = false;
  try {
    Evaluate(s.table, s.truth, s.true_field);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
  }
}

}  // namespace
}  // namespace magcal::calib
