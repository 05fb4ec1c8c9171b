// docs/spec/model.md §5 / §12 item 2: the sweep-extremes law against noise-free sweeps,
// and against a brute-force search for the extremes of a densely sampled sweep.
#include "magcal/calib/sweep_extremes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <numbers>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"
#include "magcal/model/frames.h"
#include "magcal/sim/simulator.h"

namespace magcal::calib {
namespace {

using sim::ErrorProfile;

struct Setting {
  SegmentKind kind;
  double yaw_deg, pitch_deg, roll_deg;  // the swept one is ignored
};

const std::vector<Setting>& Settings() {
  static const std::vector<Setting> s = {
      {SegmentKind::kRollSweep, 0, 0, 0},     {SegmentKind::kRollSweep, 135, 20, 0},
      {SegmentKind::kRollSweep, -60, -35, 0}, {SegmentKind::kYawSweep, 0, 0, 0},
      {SegmentKind::kYawSweep, 0, 0, 215},    {SegmentKind::kYawSweep, 0, 25, 70},
      {SegmentKind::kPitchSweep, 40, 0, 0},   {SegmentKind::kPitchSweep, 200, 0, 100}};
  return s;
}

SweepAxis AxisOf(SegmentKind kind) {
  return kind == SegmentKind::kRollSweep  ? SweepAxis::kRoll
         : kind == SegmentKind::kYawSweep ? SweepAxis::kYaw
                                          : SweepAxis::kPitch;
}

// A table with one sweep per setting: `turns` turns of `n` samples from `start_deg`,
// in direction `dir` (+1 or −1).
SampleTable Sweeps(const SensorModel& truth, const ReferenceField& field, int n, int turns,
                   double start_deg, double dir) {
  SampleTable t;
  int id = 0;
  for (const Setting& s : Settings()) {
    t.segments.push_back({id, s.kind, SegmentRole::kFit});
    for (int k = 0; k < n * turns; ++k) {
      const double swept = start_deg + dir * 360.0 * k / n;
      double rec = std::fmod(swept, 360.0);
      if (rec < 0) rec += 360.0;
      Sample row{id, s.yaw_deg, s.pitch_deg, s.roll_deg, {}};
      (s.kind == SegmentKind::kRollSweep  ? row.roll_deg
       : s.kind == SegmentKind::kYawSweep ? row.yaw_deg
                                          : row.pitch_deg) = rec;
      row.v = sim::IdealOutput(truth, field, row.yaw_deg, row.pitch_deg, row.roll_deg);
      t.rows.push_back(row);
    }
    ++id;
  }
  return t;
}

// The law of §5: sum and difference for axis i.
std::pair<double, double> Law(const SensorModel& m, const ReferenceField& field, const Setting& s,
                              int i) {
  const SweepAxis axis = AxisOf(s.kind);
  const double y = DegToRad(s.yaw_deg), p = DegToRad(s.pitch_deg), r = DegToRad(s.roll_deg);
  const Eigen::Vector3d wn = SweepAxisNav(axis, y, p, r), wb = SweepAxisBody(axis, y, p, r);
  const Eigen::Vector3d mi = m.matrix.row(i);
  const double proj = mi.dot(wb);
  return {2.0 * m.offset(i) + 2.0 * field.nse_nT.dot(wn) * proj,
          2.0 * field.nse_nT.cross(wn).norm() * std::sqrt(mi.squaredNorm() - proj * proj)};
}

TEST(SweepExtremes, SinusoidExtremesOfNoiseFreeSweepsObeyTheSweepLaw) {
  const SensorModel truth = ErrorProfile{}.Truth();
  const ReferenceField field = sim::ChengduIgrf2020();
  const SampleTable t = Sweeps(truth, field, 36, 2, 17.3, 1.0);
  const auto ex = ExtractSweepExtremes(t, SegmentRole::kFit);
  ASSERT_EQ(ex.size(), Settings().size());
  for (std::size_t k = 0; k < ex.size(); ++k) {
    EXPECT_EQ(ex[k].turns, 2);
    for (int i = 0; i < 3; ++i) {
      const auto [sum, diff] = Law(truth, field, Settings()[k], i);
      EXPECT_NEAR(ex[k].Sum()(i), sum, 1e-12) << "sweep " << k << " axis " << i;
      EXPECT_NEAR(ex[k].Difference()(i), diff, 1e-12) << "sweep " << k << " axis " << i;
    }
  }
}

TEST(SweepExtremes, ReverseSweepsAndUnwrappedStartsGiveTheSameExtremes) {
  const SensorModel truth = ErrorProfile{}.Truth();
  const ReferenceField field = sim::ChengduIgrf2020();
  const auto fwd = ExtractSweepExtremes(Sweeps(truth, field, 24, 3, 350.0, 1.0), SegmentRole::kFit);
  const auto rev = ExtractSweepExtremes(Sweeps(truth, field, 24, 3, 5.0, -1.0), SegmentRole::kFit);
  ASSERT_EQ(fwd.size(), rev.size());
  for (std::size_t k = 0; k < fwd.size(); ++k) {
    EXPECT_EQ(rev[k].turns, 3);
    EXPECT_LT((fwd[k].max_V - rev[k].max_V).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((fwd[k].min_V - rev[k].min_V).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Golden-section search for the maximum of f on [a, b].
template <typename F>
double GoldenMax(F f, double a, double b) {
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int it = 0; it < 200 && b - a > 1e-13; ++it) {
    if (f(c) > f(d)) {
      b = d;
    } else {
      a = c;
    }
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  return f(0.5 * (a + b));
}

TEST(SweepExtremes, LawMatchesBruteForceExtremesOfADenseSweep) {
  const SensorModel truth = ErrorProfile{}.Truth();
  const ReferenceField field = sim::ChengduIgrf2020();
  for (const Setting& s : Settings()) {
    for (int i = 0; i < 3; ++i) {
      auto v = [&](double swept_deg) {
        Setting a = s;
        (s.kind == SegmentKind::kRollSweep  ? a.roll_deg
         : s.kind == SegmentKind::kYawSweep ? a.yaw_deg
                                            : a.pitch_deg) = swept_deg;
        return sim::IdealOutput(truth, field, a.yaw_deg, a.pitch_deg, a.roll_deg)(i);
      };
      // Dense grid, then refine around the best grid point in both directions.
      int kmax = 0, kmin = 0;
      for (int k = 0; k < 3600; ++k) {
        if (v(0.1 * k) > v(0.1 * kmax)) kmax = k;
        if (v(0.1 * k) < v(0.1 * kmin)) kmin = k;
      }
      const double vmax = GoldenMax(v, 0.1 * kmax - 0.2, 0.1 * kmax + 0.2);
      const double vmin =
          -GoldenMax([&](double t) { return -v(t); }, 0.1 * kmin - 0.2, 0.1 * kmin + 0.2);
      const auto [sum, diff] = Law(truth, field, s, i);
      EXPECT_NEAR(vmax + vmin, sum, 1e-10);
      EXPECT_NEAR(vmax - vmin, diff, 1e-10);
    }
  }
}

TEST(SweepExtremes, MaxMinOfACoarseGridFallsInsideTheTrueExtremes) {
  const SensorModel truth = ErrorProfile{}.Truth();
  const ReferenceField field = sim::ChengduIgrf2020();
  const int n = 36;
  const auto ex = ExtractSweepExtremes(Sweeps(truth, field, n, 2, 3.0, 1.0), SegmentRole::kFit,
                                       {.method = ExtremesMethod::kMaxMin});
  for (std::size_t k = 0; k < ex.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      const auto [sum, diff] = Law(truth, field, Settings()[k], i);
      // Sampling a sinusoid every 10° loses at most amplitude·(1 − cos 5°).
      EXPECT_LE(ex[k].Difference()(i), diff + 1e-12);
      EXPECT_GE(ex[k].Difference()(i), diff * std::cos(DegToRad(180.0 / n)) - 1e-12);
    }
  }
}

TEST(SweepExtremes, RefusesASweepThatDoesNotCompleteATurn) {
  const SensorModel truth = ErrorProfile{}.Truth();
  SampleTable t = Sweeps(truth, sim::ChengduIgrf2020(), 36, 1, 0.0, 1.0);
  // Keep only the first 30 of 36 samples of segment 0 (300° of roll).
  std::vector<Sample> rows;
  int kept = 0;
  for (const Sample& s : t.rows) {
    if (s.segment == 0 && ++kept > 30) continue;
    rows.push_back(s);
  }
  t.rows = rows;
  try {
    ExtractSweepExtremes(t, SegmentRole::kFit);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    EXPECT_NE(std::string(e.what()).find("roll_sweep segment 0 does not complete a full turn"),
              std::string::npos)
        << e.what();
  }
}

TEST(SweepExtremes, RefusesASweepWhoseFixedAngleChanges) {
  SampleTable t = Sweeps(ErrorProfile{}.Truth(), sim::ChengduIgrf2020(), 36, 1, 0.0, 1.0);
  t.rows[5].pitch_deg += 1.0;
  EXPECT_THROW(ExtractSweepExtremes(t, SegmentRole::kFit), Error);
  t = Sweeps(ErrorProfile{}.Truth(), sim::ChengduIgrf2020(), 36, 1, 0.0, 1.0);
  t.rows[7].v(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ExtractSweepExtremes(t, SegmentRole::kFit), Error);
  t.attitudes_known = false;
  EXPECT_THROW(ExtractSweepExtremes(t, SegmentRole::kFit), Error);
}

TEST(SweepExtremes, OnlyTheRequestedRoleIsUsed) {
  SampleTable t = Sweeps(ErrorProfile{}.Truth(), sim::ChengduIgrf2020(), 36, 1, 0.0, 1.0);
  t.segments[2].role = SegmentRole::kValidate;
  EXPECT_EQ(ExtractSweepExtremes(t, SegmentRole::kFit).size(), Settings().size() - 1);
  EXPECT_EQ(ExtractSweepExtremes(t, SegmentRole::kValidate).size(), 1u);
}

}  // namespace
}  // namespace magcal::calib
