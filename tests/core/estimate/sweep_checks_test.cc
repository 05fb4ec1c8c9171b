// A sweep must turn its swept angle (core/src/estimate/acquisition_checks.h, docs/spec/api.md
// §3.1): swapped angle columns and an encoder that reads nothing are refused at once, naming
// the segment and the columns, instead of being fitted (a swapped full-size run took ~47 s to
// end in a rejected calibration); good runs, wrapped angles and partial turns pass.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "acquisition_checks.h"
#include "magcal/common/error.h"
#include "test_support.h"

namespace magcal {
namespace {

using ::testing::HasSubstr;
using testing::Reduced;
using testing::Simulate;

SampleTable ReducedTable(std::uint64_t seed) {
  return Simulate(Reduced(sim::SimulationOptions::ScenarioA(), seed, 36)).table;
}

std::string Refusal(const SampleTable& t) {
  try {
    detail::CheckSweepsTurn(t);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    return e.what();
  }
  return "";
}

TEST(SweepsTurn, AGoodRunPassesWithItsAnglesAsRecordedOrWrapped) {
  SampleTable t = ReducedTable(31);
  EXPECT_EQ(Refusal(t), "");
  // Angles reported in −180…180 or unwrapped over several turns are the same sweeps.
  for (Sample& s : t.rows) s.roll_deg = s.roll_deg > 180.0 ? s.roll_deg - 360.0 : s.roll_deg;
  EXPECT_EQ(Refusal(t), "");
  for (std::size_t i = 0; i < t.rows.size(); ++i) t.rows[i].yaw_deg += i % 2 ? 720.0 : 0.0;
  EXPECT_EQ(Refusal(t), "");
  // A quarter turn is a sweep too (the fit judges its coverage).
  SampleTable quarter = ReducedTable(32);
  std::vector<Sample> kept;
  for (const Sample& s : quarter.rows) {
    const Segment* seg = quarter.FindSegment(s.segment);
    const double swept = seg->kind == SegmentKind::kRollSweep  ? s.roll_deg
                         : seg->kind == SegmentKind::kYawSweep ? s.yaw_deg
                                                               : 0.0;
    if (seg->kind == SegmentKind::kStatic || swept < 90.0) kept.push_back(s);
  }
  quarter.rows = kept;
  EXPECT_EQ(Refusal(quarter), "");
  // Without attitudes there is nothing to check.
  SampleTable free = ReducedTable(33);
  free.attitudes_known = false;
  for (Sample& s : free.rows) s.roll_deg = 0.0;
  EXPECT_EQ(Refusal(free), "");
}

TEST(SweepsTurn, SwappedYawAndRollColumnsAreNamedWithTheFirstSegmentAndTheCount) {
  SampleTable t = ReducedTable(34);
  std::size_t sweeps = 0;
  for (const Segment& s : t.segments) sweeps += s.kind != SegmentKind::kStatic ? 1 : 0;
  for (Sample& s : t.rows) std::swap(s.yaw_deg, s.roll_deg);
  const std::string why = Refusal(t);
  EXPECT_THAT(why, HasSubstr("segment 0 is a roll_sweep, but its roll_deg stays between"));
  EXPECT_THAT(why, HasSubstr("while its yaw_deg turns through"));
  EXPECT_THAT(why, HasSubstr("the yaw_deg and roll_deg columns look swapped"));
  // Every roll sweep and every yaw sweep is refused: all but the first are counted.
  EXPECT_THAT(why, HasSubstr("; " + std::to_string(sweeps - 1) + " more sweep segments"));
}

TEST(SweepsTurn, AnEncoderThatReadsNothingIsNamed) {
  SampleTable t = ReducedTable(35);
  for (Sample& s : t.rows) {
    if (t.FindSegment(s.segment)->kind == SegmentKind::kRollSweep) s.roll_deg = 12.0;
  }
  const std::string why = Refusal(t);
  EXPECT_THAT(why, HasSubstr("stays between 12.0° and 12.0° and none of its angles turns"));
  EXPECT_THAT(why, HasSubstr("the roll_deg encoder reads nothing"));
}

TEST(SweepsTurn, CalibrateRefusesASwappedRunBeforeFitting) {
  SampleTable t = ReducedTable(36);
  for (Sample& s : t.rows) std::swap(s.yaw_deg, s.roll_deg);
  CalibrationInput in;
  in.table = t;
  in.reference = Simulate(Reduced(sim::SimulationOptions::ScenarioA(), 36, 36)).reference_field;
  in.method = Method::kRobust;
  try {
    (void)Calibrate(in);
    FAIL() << "a swapped run was fitted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    EXPECT_THAT(e.what(), HasSubstr("look swapped"));
  }
}

}  // namespace
}  // namespace magcal
