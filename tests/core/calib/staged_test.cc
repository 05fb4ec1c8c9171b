// docs/spec/model.md §12 items 3–6: the staged solution on simulated data with known truth.
#include "magcal/calib/staged.h"

#include <gtest/gtest.h>

#include "magcal/calib/metrics.h"
#include "magcal/common/error.h"
#include "magcal/sim/simulator.h"

namespace magcal::calib {
namespace {

using sim::ErrorProfile;
using sim::Simulation;
using sim::SimulationOptions;

double RelativeError(const Eigen::MatrixXd& est, const Eigen::MatrixXd& truth) {
  return (est - truth).norm() / truth.norm();
}

Simulation NoiseFreeSmall(int samples_per_turn = 36) {
  SimulationOptions o = SimulationOptions::NoiseFree();
  o.samples_per_turn = samples_per_turn;
  o.turns = 1;
  return sim::SimulateProtocol(ErrorProfile{}, o);
}

void ExpectStagedParametersExact(const StagedParameters& est, const StagedParameters& truth,
                                 double tol) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(est.gain(i) / truth.gain(i) - 1.0), tol) << "L axis " << i;
    EXPECT_LT(std::abs(est.offset(i) / truth.offset(i) - 1.0), tol) << "c axis " << i;
  }
  EXPECT_LT((est.unit_rows - truth.unit_rows).cwiseAbs().maxCoeff(), tol);
}

TEST(StagedSolver, RecoversNoiseFreeParametersExactly) {
  const Simulation s = NoiseFreeSmall();
  const StagedParameters truth = StagedParameters::FromModel(s.truth);
  for (OffsetSource src : {OffsetSource::kEllipsoidCentre, OffsetSource::kSweepIntercepts}) {
    StagedOptions opt;
    opt.offset_source = src;
    const StagedResult r = SolveStaged(s.table, s.reference_field, opt);
    EXPECT_LT(RelativeError(r.model.matrix, s.truth.matrix), 1e-8);
    EXPECT_LT(RelativeError(r.model.offset, s.truth.offset), 1e-8);
    ExpectStagedParametersExact(r.staged, truth, 1e-8);
    EXPECT_NEAR(r.a13_from_yaw_sweeps, truth.unit_rows(0, 2), 1e-8);
    EXPECT_LT(r.difference_intercept_V.cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT(r.attitude_fit_rms_nT.maxCoeff(), 1e-6);
    EXPECT_EQ(r.roll_sweeps, 144);
    EXPECT_EQ(r.yaw_sweeps, 72);
    EXPECT_EQ(r.static_samples, 288);
  }
}

TEST(StagedSolver, EllipsoidCentreEqualsTheOffsetOnNoiseFreeStaticData) {
  const Simulation s = NoiseFreeSmall(12);
  const StagedResult r = SolveStaged(s.table, s.reference_field);
  EXPECT_LT((r.ellipsoid_centre_V - s.truth.offset).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(r.offset_difference_V.cwiseAbs().maxCoeff(), 1e-9);
}

TEST(StagedSolver, WithoutRenormalisationTheModelIsTheSame) {
  const Simulation s = NoiseFreeSmall(12);
  StagedOptions opt;
  opt.renormalise_rows = false;
  const StagedResult a = SolveStaged(s.table, s.reference_field, opt);
  const StagedResult b = SolveStaged(s.table, s.reference_field);
  EXPECT_LT(RelativeError(a.model.matrix, b.model.matrix), 1e-12);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(b.staged.unit_rows.row(i).norm(), 1.0, 1e-14);
}

TEST(GeneralisedSweeps, RecoverNoiseFreeModelExactly) {
  const Simulation s = NoiseFreeSmall(12);
  const GeneralisedSweepResult r = SolveGeneralisedSweeps(s.table, s.reference_field);
  EXPECT_LT(RelativeError(r.model.matrix, s.truth.matrix), 1e-8);
  EXPECT_LT(RelativeError(r.model.offset, s.truth.offset), 1e-8);
  EXPECT_EQ(r.sweeps, 216);
  EXPECT_LT(r.sum_fit_rms_V.maxCoeff(), 1e-10);
}

// Full-size protocol (both repetitions) with 1 mV noise, shared by the tests below.
class ScenarioA : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim_ = new Simulation(sim::SimulateProtocol(ErrorProfile{}, SimulationOptions::ScenarioA()));
  }
  static void TearDownTestSuite() {
    delete sim_;
    sim_ = nullptr;
  }
  static Simulation* sim_;
};
Simulation* ScenarioA::sim_ = nullptr;

TEST_F(ScenarioA, StagedModelIsWithin1e3AndHeldOutErrorsAreAsInModelSection14) {
  const StagedResult r = SolveStaged(sim_->table, sim_->reference_field);
  EXPECT_LT(RelativeError(r.model.matrix, sim_->truth.matrix), 1e-3);
  // Ellipsoid centre within 0.16 mV-ish, intercepts far better (§14.3).
  EXPECT_LT((r.ellipsoid_centre_V - sim_->truth.offset).cwiseAbs().maxCoeff(), 3e-4);
  EXPECT_LT((r.intercept_offset_V - sim_->truth.offset).cwiseAbs().maxCoeff(), 2e-5);
  const Evaluation e = Evaluate(sim_->table, r.model, sim_->reference_field);
  EXPECT_EQ(e.field_nT.count, 288u);
  // §14.3: 69 nT max / 26 nT rms, 0.19° max roll on held-out static points.
  EXPECT_GT(e.field_nT.max, 50.0);
  EXPECT_LT(e.field_nT.max, 95.0);
  EXPECT_GT(e.field_nT.rms, 20.0);
  EXPECT_LT(e.field_nT.rms, 32.0);
  EXPECT_GT(e.roll_deg.max, 0.12);
  EXPECT_LT(e.roll_deg.max, 0.30);
}

TEST_F(ScenarioA, BeforeCompensationErrorsAreThousandsOfNanotesla) {
  const StagedResult r = SolveStaged(sim_->table, sim_->reference_field);
  const Evaluation nominal = Evaluate(
      sim_->table, NominalConversion(sim_->profile.NominalGain_V_per_nT()), sim_->reference_field);
  const Evaluation per_axis =
      Evaluate(sim_->table, PerAxisConversion(r.model), sim_->reference_field);
  // §14.3: 5627 / 2893 nT and 14.9° (nominal); 2431 / 1457 nT and 6.8° (per-axis).
  EXPECT_NEAR(nominal.field_nT.max, 5627.0, 300.0);
  EXPECT_NEAR(nominal.roll_deg.max, 14.9, 1.5);
  EXPECT_NEAR(per_axis.field_nT.max, 2431.0, 250.0);
  EXPECT_NEAR(per_axis.roll_deg.max, 6.8, 1.0);
}

TEST_F(ScenarioA, MaxMinExtremesBiasTheGainsHighAndSinusoidExtremesDoNot) {
  const StagedParameters truth = StagedParameters::FromModel(sim_->truth);
  StagedOptions paper;
  paper.extremes.method = ExtremesMethod::kMaxMin;
  const StagedResult mm = SolveStaged(sim_->table, sim_->reference_field, paper);
  const StagedResult sf = SolveStaged(sim_->table, sim_->reference_field);
  for (int i = 0; i < 3; ++i) {  // the gains as the sweeps give them, before stage (d)
    const double bias_mm = mm.sweep_gain_V_per_nT(i) / truth.gain(i) - 1.0;
    const double bias_sf = sf.sweep_gain_V_per_nT(i) / truth.gain(i) - 1.0;
    EXPECT_GT(bias_mm, 2e-4) << "axis " << i;  // §14.3: +0.04…0.06 %
    EXPECT_LT(bias_mm, 9e-4) << "axis " << i;
    EXPECT_LT(std::abs(bias_sf), 5e-5) << "axis " << i;
  }
  // §14.3: M relative error 1.1e-4 with max/min extremes; stage (d) keeps it small.
  EXPECT_LT(RelativeError(mm.model.matrix, sim_->truth.matrix), 1e-3);
}

TEST_F(ScenarioA, GeneralisedSweepsAreAccurateWithNoise) {
  const GeneralisedSweepResult r = SolveGeneralisedSweeps(sim_->table, sim_->reference_field);
  EXPECT_LT(RelativeError(r.model.matrix, sim_->truth.matrix), 1e-3);
  const Evaluation e = Evaluate(sim_->table, r.model, sim_->reference_field);
  EXPECT_LT(e.field_nT.max, 100.0);
}

TEST(StagedSolver, PaperLikeScenarioLeavesHundredsOfNanoteslaAndDegreesOfRoll) {
  const Simulation s = sim::SimulateProtocol(ErrorProfile{}, SimulationOptions::ScenarioB());
  const StagedResult r = SolveStaged(s.table, s.reference_field);
  const Evaluation e = Evaluate(s.table, r.model, s.reference_field);
  // §14.4: 663 nT and 2.9° for the staged method with the IGRF reference.
  EXPECT_GT(e.field_nT.max, 300.0);
  EXPECT_LT(e.field_nT.max, 1000.0);
  EXPECT_GT(e.roll_deg.max, 1.5);
  EXPECT_LT(e.roll_deg.max, 4.5);
}

// ---- degenerate input ----------------------------------------------------------

void ExpectRefused(const SampleTable& t, const ReferenceField& f, const std::string& words) {
  try {
    SolveStaged(t, f);
    FAIL() << "expected a refusal mentioning '" << words << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

SampleTable Without(const SampleTable& t, SegmentKind kind) {
  SampleTable out = t;
  out.rows.clear();
  for (const Sample& s : t.rows) {
    if (t.FindSegment(s.segment)->kind != kind) out.rows.push_back(s);
  }
  std::erase_if(out.segments, [kind](const Segment& s) { return s.kind == kind; });
  return out;
}

TEST(StagedSolver, RefusesMissingStepsWithAReason) {
  const Simulation s = NoiseFreeSmall(12);
  ExpectRefused(Without(s.table, SegmentKind::kRollSweep), s.reference_field, "roll sweeps");
  ExpectRefused(Without(s.table, SegmentKind::kYawSweep), s.reference_field, "yaw sweeps");
  ExpectRefused(Without(s.table, SegmentKind::kStatic), s.reference_field, "static samples");
  SampleTable no_angles = s.table;
  no_angles.attitudes_known = false;
  ExpectRefused(no_angles, s.reference_field, "turntable angles");
}

TEST(StagedSolver, RefusesRollSweepsWithoutSpreadAndYawSweepsAtOneRoll) {
  const Simulation s = NoiseFreeSmall(12);
  SampleTable t = s.table;
  for (Sample& row : t.rows) {
    const Segment* seg = t.FindSegment(row.segment);
    if (seg->kind == SegmentKind::kRollSweep) {
      row.yaw_deg = 10.0;
      row.pitch_deg = 0.0;
    }
    if (seg->kind == SegmentKind::kYawSweep) row.roll_deg = 0.0;
  }
  ExpectRefused(t, s.reference_field, "same way relative to the field");
  t = s.table;
  for (Sample& row : t.rows) {
    if (t.FindSegment(row.segment)->kind == SegmentKind::kYawSweep) row.roll_deg = 40.0;
  }
  ExpectRefused(t, s.reference_field, "roll settings");
}

TEST(StagedSolver, RefusesAHorizontalReferenceFieldAndYawSweepsAwayFromPitchZero) {
  const Simulation s = NoiseFreeSmall(12);
  ExpectRefused(s.table, ReferenceField::FromNed(30000.0, 0.0, 500.0), "almost horizontal");
  SampleTable t = s.table;
  for (Sample& row : t.rows) {
    if (t.FindSegment(row.segment)->kind == SegmentKind::kYawSweep) row.pitch_deg = 10.0;
  }
  ExpectRefused(t, s.reference_field, "pitch 0");
}

TEST(StagedSolver, RefusesSweepsThatDoNotCompleteATurnAndNonFiniteSamples) {
  const Simulation s = NoiseFreeSmall(12);
  SampleTable t = s.table;
  std::erase_if(t.rows, [&](const Sample& r) { return r.segment == 3 && r.roll_deg > 200.0; });
  ExpectRefused(t, s.reference_field, "does not complete a full turn");
  t = s.table;
  t.rows[100].v(0) = std::numeric_limits<double>::quiet_NaN();  // a repetition-1 roll sweep
  ExpectRefused(t, s.reference_field, "non-finite");
}

TEST(StagedSolver, RefusesStaticSamplesThatAreNotOnAnEllipsoid) {
  const Simulation s = NoiseFreeSmall(12);
  SampleTable t = s.table;
  // A stuck Z channel makes the static samples coplanar.
  for (Sample& row : t.rows) {
    if (t.FindSegment(row.segment)->kind == SegmentKind::kStatic) row.v(2) = 2.5;
  }
  ExpectRefused(t, s.reference_field, "Ellipsoid fit");
}

}  // namespace
}  // namespace magcal::calib
