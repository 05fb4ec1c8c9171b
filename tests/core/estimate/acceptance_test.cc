// Issue 4 acceptance on simulated data (MODEL.md §11, §14), median over 10
// seeds, on the reduced protocol of test_support.h (120 samples per turn, one
// turn per sweep); held-out figures on the 288 static samples of repetition 2.
#include <gtest/gtest.h>

#include "magcal/calib/metrics.h"
#include "magcal/common/angles.h"
#include "magcal/estimate/fit_data.h"
#include "magcal/estimate/identifiability.h"
#include "magcal/estimate/linear.h"
#include "magcal/estimate/robust.h"
#include "test_support.h"

namespace magcal {
namespace {

using testing::Median;
using testing::Reduced;
using testing::Simulate;

TEST(Acceptance, ScenarioARobustAndLinearMeetTheHeldOutTargets) {
  std::vector<double> lin_f, lin_roll, rob_f, rob_roll;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const auto s = Simulate(Reduced(sim::SimulationOptions::ScenarioA(), seed));
    const auto rows = RowsWithRole(s.table, SegmentRole::kFit);
    const LinearFit lin = FitLinear(s.table, rows, s.reference_field.nse_nT);
    const RobustFit rob = FitRobust(s.table, rows, s.reference_field, lin.model);
    const auto el = calib::Evaluate(s.table, lin.model, s.reference_field);
    const auto er = calib::Evaluate(s.table, rob.model, rob.field);
    lin_f.push_back(el.field_nT.max_abs);
    lin_roll.push_back(el.roll_deg.max_abs);
    rob_f.push_back(er.field_nT.max_abs);
    rob_roll.push_back(er.roll_deg.max_abs);
  }
  EXPECT_LE(Median(lin_f), 80.0);
  EXPECT_LE(Median(lin_roll), 0.25);
  EXPECT_LE(Median(rob_f), 80.0);
  EXPECT_LE(Median(rob_roll), 0.25);
}

TEST(Acceptance, ScenarioBRobustRecoversRollInclinationAndWithScalarFTheField) {
  std::vector<double> roll, truth_roll, incl_err, f_scalar;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const auto s = Simulate(Reduced(sim::SimulationOptions::ScenarioB(), seed));
    const auto rows = RowsWithRole(s.table, SegmentRole::kFit);
    const LinearFit lin = FitLinear(s.table, rows, s.reference_field.nse_nT);
    const RobustFit rob = FitRobust(s.table, rows, s.reference_field, lin.model);
    roll.push_back(calib::Evaluate(s.table, rob.model, rob.field).roll_deg.max_abs);
    truth_roll.push_back(calib::Evaluate(s.table, s.truth, s.true_field).roll_deg.max_abs);
    incl_err.push_back(std::abs(RadToDeg(rob.inclination_rad) - s.true_field.inclination_deg()));
    // A scalar magnetometer supplies the local F; the direction still comes from IGRF.
    ReferenceField scalar = s.reference_field;
    scalar.nse_nT *= s.true_field.total_nT() / scalar.total_nT();
    const RobustFit rs = FitRobust(s.table, rows, scalar, lin.model);
    f_scalar.push_back(calib::Evaluate(s.table, rs.model, rs.field).field_nT.max_abs);
  }
  // Issue 4 asks for a median max roll error <= 0.45°. The held-out statics
  // carry their own 0.1° per-setting angle errors, so even the TRUE model
  // and field give a median of ~0.49° over these seeds (0.33–0.61°): 0.45° is
  // below the floor of this scenario. What an estimator can do is reach that
  // floor, which robust does (and MODEL.md §14.4's 0.41° is one seed).
  EXPECT_LE(Median(roll), Median(truth_roll) + 0.02);
  EXPECT_LE(Median(roll), 0.50);
  EXPECT_LE(*std::max_element(incl_err.begin(), incl_err.end()), 0.05);
  EXPECT_LE(Median(f_scalar), 120.0);
}

TEST(Identifiability, JacobianRankReproducesTheTableOfModel73) {
  const auto s = Simulate(Reduced(sim::SimulationOptions::NoiseFree(), 1, 36));
  // The static subset of the calibration repetition suffices (MODEL.md §7.3).
  std::vector<std::size_t> rows;
  for (const std::size_t i : RowsWithRole(s.table, SegmentRole::kFit)) {
    if (s.table.FindSegment(s.table.rows[i].segment)->kind == SegmentKind::kStatic) {
      rows.push_back(i);
    }
  }
  ASSERT_EQ(rows.size(), 288u);
  const std::pair<ExtraParameter, int> expected[] = {{ExtraParameter::kNone, 0},
                                                     {ExtraParameter::kTotalField, 1},
                                                     {ExtraParameter::kMountingRotation, 3},
                                                     {ExtraParameter::kYawZero, 1},
                                                     {ExtraParameter::kRollZero, 1},
                                                     {ExtraParameter::kPitchZero, 0}};
  for (const auto& [extra, null_dim] : expected) {
    const Identifiability id = AnalyseIdentifiability(s.table, rows, s.true_field, s.truth, extra);
    EXPECT_EQ(id.null_space_dim, null_dim) << ToString(extra);
    // The gap is clear: the smallest kept singular value is far above the tolerance.
    EXPECT_GT(id.singular_values(id.rank - 1), 1e-6 * id.singular_values(0)) << ToString(extra);
  }
}

}  // namespace
}  // namespace magcal
