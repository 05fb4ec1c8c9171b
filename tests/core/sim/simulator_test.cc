#include "magcal/sim/simulator.h"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <sstream>

#include "magcal/common/error.h"
#include "magcal/sim/sample_csv.h"

namespace magcal::sim {
namespace {

SimulationOptions Small() {
  SimulationOptions o = SimulationOptions::NoiseFree();
  o.samples_per_turn = 12;
  o.turns = 2;
  return o;
}

TEST(Simulator, TruthMatchesTheResultingTruthOfModelSection11) {
  const SensorModel truth = ErrorProfile{}.Truth();
  Eigen::Matrix3d m;
  m << 4.07525, 0.22784, 0.08637, 0.04640, 3.68338, 0.15155, -0.15126, 0.16674, 4.24283;
  EXPECT_LT((truth.matrix * kNanoteslaPerGauss - m).cwiseAbs().maxCoeff(), 6e-6);
  EXPECT_LT((truth.offset - Eigen::Vector3d(2.51178, 2.46080, 2.53820)).cwiseAbs().maxCoeff(),
            6e-6);
  const StagedParameters p = StagedParameters::FromModel(truth);
  EXPECT_LT((p.gain * kNanoteslaPerGauss - Eigen::Vector3d(4.08252, 3.68679, 4.24880))
                .cwiseAbs()
                .maxCoeff(),
            6e-6);
  EXPECT_NEAR(p.unit_rows(1, 0), 0.01258, 6e-6);
  EXPECT_NEAR(p.unit_rows(2, 0), -0.03560, 6e-6);
  EXPECT_NEAR(p.unit_rows(0, 1), 0.05581, 6e-6);
  EXPECT_NEAR(p.unit_rows(0, 2), 0.02116, 6e-6);
}

TEST(Simulator, ScenarioBFieldMatchesModelSection11) {
  const SimulationOptions b = SimulationOptions::ScenarioB();
  EXPECT_NEAR(b.true_field.total_nT(), 50625.9, 0.05);
  EXPECT_NEAR(b.true_field.inclination_deg(), 47.02, 0.005);
  EXPECT_NEAR(b.true_field.declination_deg(), -2.74, 0.005);
  EXPECT_NEAR(b.reference_field.total_nT(), 50944.5, 0.05);
}

TEST(Simulator, ProducesTheSection10ScheduleInBothRepetitions) {
  const Simulation sim = SimulateProtocol(ErrorProfile{}, Small());
  ASSERT_EQ(sim.table.segments.size(), 2u * kSegmentsPerRepetition);
  std::map<std::pair<SegmentRole, SegmentKind>, int> counts;
  for (const Segment& s : sim.table.segments) counts[{s.role, s.kind}]++;
  for (SegmentRole r : {SegmentRole::kFit, SegmentRole::kValidate}) {
    EXPECT_EQ((counts[{r, SegmentKind::kRollSweep}]), 144);
    EXPECT_EQ((counts[{r, SegmentKind::kYawSweep}]), 72);
    EXPECT_EQ((counts[{r, SegmentKind::kStatic}]), 4);
  }
  EXPECT_EQ(sim.table.rows.size(), 2u * ((144 + 72) * 24 + 288));
  // Step 1 settings: α ∈ {0, 20}, β every 5°; step 4 second set: α = 30, γ = 130.
  std::set<std::pair<double, double>> roll_settings;
  std::set<double> static_pitch;
  for (const Sample& s : sim.table.rows) {
    const Segment* seg = sim.table.FindSegment(s.segment);
    ASSERT_NE(seg, nullptr);
    if (seg->kind == SegmentKind::kRollSweep) roll_settings.insert({s.pitch_deg, s.yaw_deg});
    if (seg->kind == SegmentKind::kStatic) static_pitch.insert(s.pitch_deg);
    EXPECT_GE(s.roll_deg, 0.0);
    EXPECT_LT(s.roll_deg, 360.0);
  }
  EXPECT_EQ(roll_settings.size(), 144u);
  EXPECT_EQ(static_pitch, (std::set<double>{20.0, 30.0}));
}

TEST(Simulator, FullSizeRepetitionHasAbout389000Samples) {
  SimulationOptions o = SimulationOptions::NoiseFree();
  o.evaluation_repetition = false;
  const Simulation sim = SimulateProtocol(ErrorProfile{}, o);
  EXPECT_EQ(sim.table.rows.size(), 389088u);
}

TEST(Simulator, NoiseFreeSamplesFollowTheModelAtTheRecordedAngles) {
  const Simulation sim = SimulateProtocol(ErrorProfile{}, Small());
  for (std::size_t k = 0; k < sim.table.rows.size(); k += 7) {
    const Sample& s = sim.table.rows[k];
    const Eigen::Vector3d v =
        IdealOutput(sim.truth, sim.true_field, s.yaw_deg, s.pitch_deg, s.roll_deg);
    EXPECT_LT((v - s.v).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Simulator, NoiseHasTheRequestedRmsAndOutliersOnlyHitTheCalibrationRepetition) {
  SimulationOptions o = Small();
  o.samples_per_turn = 60;
  o.noise_V = 1e-3;
  o.outlier_fraction = 0.05;
  o.outlier_sigma_V = 0.5;
  const Simulation sim = SimulateProtocol(ErrorProfile{}, o);
  std::map<int, SegmentRole> role;
  for (const Segment& seg : sim.table.segments) role[seg.id] = seg.role;
  double sum_sq[2] = {0, 0};
  int big[2] = {0, 0}, n[2] = {0, 0};
  for (const Sample& s : sim.table.rows) {
    const int r = role.at(s.segment) == SegmentRole::kFit ? 0 : 1;
    const Eigen::Vector3d e =
        s.v - IdealOutput(sim.truth, sim.true_field, s.yaw_deg, s.pitch_deg, s.roll_deg);
    if (e.cwiseAbs().maxCoeff() > 0.01) {
      ++big[r];
    } else {
      sum_sq[r] += e.squaredNorm();
      n[r] += 3;
    }
  }
  EXPECT_EQ(big[1], 0);
  const double frac = big[0] / static_cast<double>(sim.table.rows.size() / 2);
  EXPECT_NEAR(frac, 0.05, 0.01);
  EXPECT_NEAR(std::sqrt(sum_sq[1] / n[1]), 1e-3, 3e-5);
}

TEST(Simulator, AngleErrorsMoveTheTrueAttitudeButNotTheRecordedAngles) {
  SimulationOptions o = Small();
  o.angle_error_deg = 0.1;
  const Simulation sim = SimulateProtocol(ErrorProfile{}, o);
  std::set<double> pitches;
  double max_dv = 0.0;
  for (const Sample& s : sim.table.rows) {
    pitches.insert(s.pitch_deg);
    const Eigen::Vector3d e =
        s.v - IdealOutput(sim.truth, sim.true_field, s.yaw_deg, s.pitch_deg, s.roll_deg);
    max_dv = std::max(max_dv, e.cwiseAbs().maxCoeff());
  }
  // Commanded fixed angles are recorded as commanded.
  EXPECT_EQ(pitches, (std::set<double>{0.0, 20.0, 30.0}));
  // 0.1° of a ~2 V amplitude is ~3.5 mV; the largest over ~1000 settings is
  // several sigmas, but far below a degree's worth (35 mV).
  EXPECT_GT(max_dv, 3e-3);
  EXPECT_LT(max_dv, 0.035);
}

TEST(Simulator, SameSeedGivesTheSameSamplesAndAnotherSeedDoesNot) {
  SimulationOptions o = Small();
  o.noise_V = 1e-3;
  const Simulation a = SimulateProtocol(ErrorProfile{}, o);
  const Simulation b = SimulateProtocol(ErrorProfile{}, o);
  o.seed = 2;
  const Simulation c = SimulateProtocol(ErrorProfile{}, o);
  EXPECT_EQ(a.table.rows[100].v, b.table.rows[100].v);
  EXPECT_NE(a.table.rows[100].v, c.table.rows[100].v);
}

TEST(Simulator, RefusesUnusableOptionsWithAReason) {
  SimulationOptions o = Small();
  o.samples_per_turn = 2;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("samples_per_turn"), std::string::npos);
  EXPECT_THROW(SimulateProtocol(ErrorProfile{}, o), Error);
  o = Small();
  o.calibration_repetition = o.evaluation_repetition = false;
  EXPECT_FALSE(o.IsValid(nullptr));
  o = Small();
  o.noise_V = -1.0;
  EXPECT_FALSE(o.IsValid(nullptr));
}

TEST(SampleCsv, WritesTheApiColumnsAndRoundTripsNumbers) {
  SimulationOptions o = Small();
  o.noise_V = 1e-3;
  o.evaluation_repetition = false;
  const Simulation sim = SimulateProtocol(ErrorProfile{}, o);
  std::ostringstream out;
  WriteSampleCsv(out, sim.table, {.kind_and_role_columns = true});
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz,kind,role");
  std::getline(in, line);
  std::istringstream row(line);
  std::string cell;
  std::vector<std::string> cells;
  while (std::getline(row, cell, ',')) cells.push_back(cell);
  ASSERT_EQ(cells.size(), 9u);
  EXPECT_EQ(std::stoi(cells[0]), sim.table.rows[0].segment);
  EXPECT_EQ(std::stod(cells[4]), sim.table.rows[0].v(0));
  EXPECT_EQ(cells[7], "roll_sweep");
  EXPECT_EQ(cells[8], "fit");
  std::size_t lines = 1;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, sim.table.rows.size());
}

TEST(SampleCsv, TruthSummaryNamesTheMatrixAndTheFields) {
  const Simulation sim = SimulateProtocol(ErrorProfile{}, Small());
  std::ostringstream out;
  WriteTruthSummary(out, sim);
  EXPECT_NE(out.str().find("truth M (V/gauss)"), std::string::npos);
  EXPECT_NE(out.str().find("4.0752"), std::string::npos);
  EXPECT_NE(out.str().find("reference field"), std::string::npos);
}

}  // namespace
}  // namespace magcal::sim
