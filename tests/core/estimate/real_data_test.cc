// Real recordings (tests/data/real/README.md): the attitude-free ellipsoid
// method on a hand-turned HMC5883L, and a known-attitude robust fit on BROAD
// trial 02 (motion-capture quaternions), each against Li–Griffiths only on the
// same data. The figures are printed (and recorded as test properties) so
// docs/estimators.md can quote them.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "magcal/common/angles.h"
#include "magcal/estimate/calibrate.h"
#include "magcal/estimate/ellipsoid.h"
#include "magcal/model/frames.h"
#include "magcal/testing/build_paths.h"
#include "test_support.h"

namespace magcal {
namespace {

const std::string kDataDir = std::string(testing::build_paths::kSourceDir) + "/tests/data/real";

/// Numeric CSV with one header line; "nan" cells parse to NaN.
std::vector<std::vector<double>> ReadCsv(const std::string& path, std::size_t columns) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> row;
    row.reserve(columns);
    const char* p = line.c_str();
    while (*p != '\0') {
      char* end = nullptr;
      row.push_back(std::strtod(p, &end));
      if (end == p) break;
      p = *end == ',' ? end + 1 : end;
    }
    if (row.size() == columns) rows.push_back(std::move(row));
  }
  return rows;
}

double MeanNorm(const std::vector<Eigen::Vector3d>& v) {
  double s = 0.0;
  for (const auto& x : v) s += x.norm();
  return s / static_cast<double>(v.size());
}

void Report(const std::string& key, double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4f", value);
  ::testing::Test::RecordProperty(key, text);
}

// ---------------------------------------------------------------------------
// Quaternion (scalar first, sensor → ENU) to turntable angles (docs/spec/model.md §1–2).
//
// The quaternion's rotation R maps sensor coordinates to ENU: v_ENU = R v_s.
// NSE → ENU is a permutation P (E = z_NSE, N = x_NSE, U = y_NSE), so the
// sensor (body) field is B_b = Rᵀ P b_NSE, i.e. C = Rᵀ P. C(β, α, γ) =
// Rx(γ) Rz(α) Ry(β) has the nose (row 0) (cα cβ, sα, −cα sβ), which gives α
// and β; γ then follows from the pure roll Rx(γ) = C Ry(β)ᵀ Rz(α)ᵀ, which
// stays well defined near α = ±90°.
struct Attitude {
  double yaw_deg, pitch_deg, roll_deg;
};

Eigen::Matrix3d EnuFromNse() {
  Eigen::Matrix3d p;
  p << 0, 0, 1,  // E
      1, 0, 0,   // N
      0, 1, 0;   // U
  return p;
}

Attitude AttitudeFromSensorToEnu(const Eigen::Quaterniond& q_sensor_to_enu) {
  const Eigen::Matrix3d c =
      q_sensor_to_enu.normalized().toRotationMatrix().transpose() * EnuFromNse();
  const double alpha = std::atan2(c(0, 1), std::hypot(c(0, 0), c(0, 2)));
  const double beta = std::atan2(-c(0, 2), c(0, 0));
  const Eigen::Matrix3d x = c * RotY(beta).transpose() * RotZ(alpha).transpose();
  const double gamma = std::atan2(x(1, 2), x(1, 1));
  return {RadToDeg(beta), RadToDeg(alpha), RadToDeg(gamma)};
}

/// Independent construction for the check: the body starts aligned with NSE
/// (x = North, y = Up, z = East, i.e. in ENU the columns (0,1,0), (0,0,1),
/// (1,0,0)), then turns by yaw about its y, pitch about its new z, roll about
/// its new x (intrinsic, right-handed, docs/spec/model.md §2.1).
Eigen::Quaterniond SensorToEnuFromAngles(double yaw_deg, double pitch_deg, double roll_deg) {
  const Eigen::Quaterniond q0(EnuFromNse());
  return q0 * Eigen::AngleAxisd(DegToRad(yaw_deg), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(DegToRad(pitch_deg), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(DegToRad(roll_deg), Eigen::Vector3d::UnitX());
}

TEST(QuaternionConversion, ReproducesTheTurntableRotationOfKnownAngles) {
  // Zero attitude: the sensor's x (nose) points North, y Up, z East.
  const Eigen::Matrix3d r0 = SensorToEnuFromAngles(0, 0, 0).toRotationMatrix();
  EXPECT_LT((r0 * Eigen::Vector3d::UnitX() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-15);
  EXPECT_LT((r0 * Eigen::Vector3d::UnitY() - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
  // Positive yaw turns the nose from North toward West (docs/spec/model.md §2.1).
  const Eigen::Vector3d nose = SensorToEnuFromAngles(10, 0, 0).toRotationMatrix().col(0);
  EXPECT_LT(nose(0), 0.0);
  for (const Attitude a : {Attitude{0, 0, 0}, Attitude{37, -12, 140}, Attitude{-170, 65, -20},
                           Attitude{250, 89.5, 33}, Attitude{5, -88, 271}}) {
    const Attitude back =
        AttitudeFromSensorToEnu(SensorToEnuFromAngles(a.yaw_deg, a.pitch_deg, a.roll_deg));
    const Eigen::Matrix3d c0 =
        NavToBody(DegToRad(a.yaw_deg), DegToRad(a.pitch_deg), DegToRad(a.roll_deg));
    const Eigen::Matrix3d c1 =
        NavToBody(DegToRad(back.yaw_deg), DegToRad(back.pitch_deg), DegToRad(back.roll_deg));
    EXPECT_LT((c0 - c1).cwiseAbs().maxCoeff(), 1e-12) << a.yaw_deg << " " << a.pitch_deg;
  }
}

/// Builds a known-attitude sample table from per-sample sensor→ENU
/// quaternions: one static segment of role "fit" (segment 0) and one of role
/// "validate" (segment 1), each row in the one its role names.
SampleTable TableFromQuaternions(const std::vector<Eigen::Vector3d>& v,
                                 const std::vector<Eigen::Quaterniond>& q,
                                 const std::vector<SegmentRole>& role) {
  SampleTable t;
  t.attitudes_known = true;
  t.segments.push_back({0, SegmentKind::kStatic, SegmentRole::kFit});
  t.segments.push_back({1, SegmentKind::kStatic, SegmentRole::kValidate});
  for (std::size_t k = 0; k < v.size(); ++k) {
    const Attitude a = AttitudeFromSensorToEnu(q[k]);
    Sample s;
    s.segment = role[k] == SegmentRole::kFit ? 0 : 1;
    s.yaw_deg = a.yaw_deg;
    s.pitch_deg = a.pitch_deg;
    s.roll_deg = a.roll_deg;
    s.v = v[k];
    t.rows.push_back(s);
  }
  return t;
}

TEST(QuaternionConversion, KnownAttitudeFitOnQuaternionDataRecoversTheSensor) {
  // A simulated sensor turned through random attitudes, the attitudes given
  // only as sensor→ENU quaternions (as BROAD gives them).
  const SensorModel truth = sim::ErrorProfile{}.Truth();
  const ReferenceField field = ReferenceField::FromFid(44300.0, 66.0, 3.0);
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Quaterniond> q;
  std::vector<SegmentRole> role;
  for (int k = 0; k < 600; ++k) {
    const Eigen::Quaterniond r = Eigen::Quaterniond::UnitRandom();
    // The field in the sensor frame straight from the quaternion: Rᵀ · b_ENU.
    const Eigen::Vector3d b_enu = EnuFromNse() * field.nse_nT;
    v.push_back(truth.Predict(r.toRotationMatrix().transpose() * b_enu));
    q.push_back(Eigen::Quaterniond(r.w(), r.x(), r.y(), r.z()));
    role.push_back(k % 2 == 0 ? SegmentRole::kFit : SegmentRole::kValidate);
  }
  CalibrationInput in;
  in.table = TableFromQuaternions(v, q, role);
  in.reference = ReferenceField::FromFid(44300.0, 60.0, 0.0);  // F right, direction off by 6°
  in.method = Method::kRobust;
  const CalibrationOutcome out = Calibrate(in);
  EXPECT_LT((out.model.matrix - truth.matrix).norm() / truth.matrix.norm(), 1e-8);
  ASSERT_TRUE(out.inclination_deg && out.declination_deg);
  EXPECT_NEAR(*out.inclination_deg, 66.0, 1e-6);
  EXPECT_NEAR(*out.declination_deg, 3.0, 1e-6);
  EXPECT_LT(out.field_error_after_nT.max, 1e-4);
}

// ---------------------------------------------------------------------------
// HMC5883L, hand-turned, no attitudes: the ellipsoid method against its own
// Li–Griffiths start.

TEST(RealData, HmcEllipsoidRefinementIsNoWorseThanLiGriffiths) {
  const auto rows = ReadCsv(kDataDir + "/hmc5883l-full-sphere/full-sphere_hmc5883l.csv", 4);
  ASSERT_EQ(rows.size(), 8190u);
  std::vector<Eigen::Vector3d> v;
  for (const auto& r : rows) v.emplace_back(r[1], r[2], r[3]);  // gauss
  // No site field is known for this board: hold F at the mean raw norm (the
  // scale of M is not observable without one, docs/spec/model.md §7.3).
  const double f = 1.0e5 * MeanNorm(v);
  const EllipsoidResult e = FitEllipsoidRefined(v, f);
  const double lg_all = FieldNormRmsPercent(v, e.li_griffiths, f);
  const double ref_all = FieldNormRmsPercent(v, e.model, f);
  std::cout << "HMC5883L full sphere (" << v.size() << " samples, F = " << f
            << " nT assumed): rms of |B| - F over all samples, % of F: raw "
            << FieldNormRmsPercent(
                   v, SensorModel{1e-5 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()}, f)
            << ", Li-Griffiths " << lg_all << ", refined " << ref_all << "; over the "
            << e.samples_used << " inliers (" << e.outliers << " rejected): Li-Griffiths "
            << e.li_griffiths_rms_percent << ", refined " << e.refined_rms_percent << "; coverage "
            << e.sphere_coverage << "\n";
  Report("hmc_li_griffiths_rms_percent", lg_all);
  Report("hmc_refined_rms_percent", ref_all);
  EXPECT_LE(e.refined_rms_percent, e.li_griffiths_rms_percent);
  EXPECT_LE(ref_all, lg_all);
  // And the service path picks the ellipsoid method for attitude-free data.
  CalibrationInput in;
  in.table.attitudes_known = false;
  in.table.segments.push_back({0, SegmentKind::kStatic, SegmentRole::kFit});
  for (const auto& x : v) {
    Sample s;
    s.v = x;
    in.table.rows.push_back(s);
  }
  in.reference = ReferenceField::FromFid(f, 0.0, 0.0);
  const CalibrationOutcome out = Calibrate(in);
  EXPECT_EQ(out.method_used, Method::kEllipsoid);
  EXPECT_NEAR(100.0 * out.field_error_after_nT.rms / f, ref_all, 1e-6);
}

// ---------------------------------------------------------------------------
// BROAD trial 02: known attitudes (optical motion capture), µT, indoor field.

struct Broad {
  std::vector<Eigen::Vector3d> v;  // µT
  std::vector<Eigen::Quaterniond> q;
};

Broad LoadBroad() {
  const auto rows =
      ReadCsv(kDataDir + "/broad-undisturbed-02/02_undisturbed_slow_rotation_B.csv", 15);
  EXPECT_EQ(rows.size(), 53240u);
  Broad b;
  for (const auto& r : rows) {
    const Eigen::Vector3d m(r[1], r[2], r[3]);
    const Eigen::Quaterniond q(r[10], r[11], r[12], r[13]);  // scalar first
    if (!m.allFinite() || !q.coeffs().allFinite()) continue;
    b.v.push_back(m);
    b.q.push_back(q.normalized());
  }
  return b;
}

/// The raw readings as a model: µT per nT, no offset.
SensorModel RawModel() { return {1e-3 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()}; }

/// The local field (NSE, nT) that a compensation implies on the samples idx:
/// the direction of the mean attitude-rotated compensated field, held at the
/// total f. With RawModel() and f = the mean raw norm this is the start of
/// the robust fit (the indoor field is not IGRF's).
ReferenceField ImpliedField(const Broad& b, const std::vector<std::size_t>& idx,
                            const SensorModel& model, double f) {
  const Compensator comp(model);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const std::size_t k : idx) {
    sum += EnuFromNse().transpose() * (b.q[k].toRotationMatrix() * comp.Apply(b.v[k]));
  }
  return {sum.normalized() * f};
}

/// rms over idx of |B̂ − C b| (nT): the compensated vector against the
/// attitude-rotated local field, the quantity a heading depends on.
double VectorRms(const Broad& b, const std::vector<std::size_t>& idx, const SensorModel& model,
                 const ReferenceField& field) {
  const Compensator comp(model);
  const Eigen::Vector3d b_enu = EnuFromNse() * field.nse_nT;
  double ss = 0.0;
  for (const std::size_t k : idx) {
    ss += (comp.Apply(b.v[k]) - b.q[k].toRotationMatrix().transpose() * b_enu).squaredNorm();
  }
  return std::sqrt(ss / static_cast<double>(idx.size()));
}

struct Figures {
  // |B| − F rms on the evaluation samples, % of F.
  double lg_norm = 0.0, ellipsoid_norm = 0.0, robust_norm = 0.0;
  // |B̂ − C b| rms on the evaluation samples, nT; each model with the local
  // field direction it implies on the fit samples (robust: its estimate).
  double raw_vector = 0.0, lg_vector = 0.0, robust_vector = 0.0;
};

/// Fits on the samples fit_idx, evaluates on the samples eval_idx.
Figures FitAndEvaluate(const Broad& b, const std::vector<std::size_t>& fit_idx,
                       const std::vector<std::size_t>& eval_idx, bool print_gates) {
  double norm = 0.0;
  for (const std::size_t k : fit_idx) norm += b.v[k].norm();
  const double f = 1000.0 * norm / static_cast<double>(fit_idx.size());  // nT
  std::vector<Eigen::Vector3d> v, fit_v, eval_v;
  std::vector<Eigen::Quaterniond> q;
  std::vector<SegmentRole> role;
  for (const std::size_t k : fit_idx) {
    v.push_back(b.v[k]);
    q.push_back(b.q[k]);
    role.push_back(SegmentRole::kFit);
    fit_v.push_back(b.v[k]);
  }
  for (const std::size_t k : eval_idx) {
    v.push_back(b.v[k]);
    q.push_back(b.q[k]);
    role.push_back(SegmentRole::kValidate);
    eval_v.push_back(b.v[k]);
  }

  // Known attitudes: the service's robust method, F held at the mean raw
  // norm, (I, D) free from the raw data's implied direction.
  CalibrationInput in;
  in.table = TableFromQuaternions(v, q, role);
  in.reference = ImpliedField(b, fit_idx, RawModel(), f);
  in.method = Method::kRobust;
  const CalibrationOutcome out = Calibrate(in);
  // No attitudes: Li–Griffiths and its refinement on the same fit samples.
  const EllipsoidResult e = FitEllipsoidRefined(fit_v, f);

  Figures h;
  h.lg_norm = FieldNormRmsPercent(eval_v, e.li_griffiths, f);
  h.ellipsoid_norm = FieldNormRmsPercent(eval_v, e.model, f);
  h.robust_norm = FieldNormRmsPercent(eval_v, out.model, f);
  h.raw_vector = VectorRms(b, eval_idx, RawModel(), in.reference);
  h.lg_vector = VectorRms(b, eval_idx, e.li_griffiths, ImpliedField(b, fit_idx, e.li_griffiths, f));
  h.robust_vector = VectorRms(b, eval_idx, out.model, out.reference_used);
  if (print_gates) {
    std::cout << "  robust: F held at " << f << " nT, estimated I " << *out.inclination_deg
              << " deg, D " << *out.declination_deg << " deg (relative to the ENU north), "
              << out.samples_used << " samples used, " << out.outliers_rejected
              << " outliers; gates " << (out.quality.passed ? "pass" : "FAIL") << ":";
    for (const Gate& g : out.quality.gates) {
      std::cout << " " << g.name << "=" << g.value << (g.passed ? "" : "(fail)");
    }
    std::cout << "\n";
  }
  return h;
}

void Print(const char* what, const Figures& h) {
  std::printf(
      "  %s: |B| rms %% of F: Li-Griffiths %.3f, ellipsoid refined %.3f, robust (attitudes) "
      "%.3f; vector rms nT: raw %.0f, Li-Griffiths %.0f, robust %.0f\n",
      what, h.lg_norm, h.ellipsoid_norm, h.robust_norm, h.raw_vector, h.lg_vector, h.robust_vector);
}

void Record(const std::string& prefix, const Figures& h) {
  Report(prefix + "_li_griffiths_norm_rms_percent", h.lg_norm);
  Report(prefix + "_ellipsoid_norm_rms_percent", h.ellipsoid_norm);
  Report(prefix + "_robust_norm_rms_percent", h.robust_norm);
  Report(prefix + "_li_griffiths_vector_rms_nT", h.lg_vector);
  Report(prefix + "_robust_vector_rms_nT", h.robust_vector);
}

TEST(RealData, BroadKnownAttitudeFitFollowsTheFieldBetterThanLiGriffiths) {
  const Broad b = LoadBroad();
  ASSERT_GT(b.v.size(), 40000u);
  // 285.7 Hz of a slow rotation: every 4th sample (≈ 71 Hz) keeps the
  // attitudes' coverage and cuts the fit time; consecutive samples are
  // strongly correlated anyway.
  constexpr std::size_t kStride = 4;
  std::vector<std::size_t> all, even, odd, first, second;
  const std::size_t n = b.v.size();
  for (std::size_t k = 0; k < n; k += kStride) {
    all.push_back(k);
    ((k / kStride) % 2 == 0 ? even : odd).push_back(k);
    (k < n / 2 ? first : second).push_back(k);
  }
  std::cout << "BROAD trial 02: " << n << " samples with a quaternion (of 53240), every " << kStride
            << "th used\n";

  // (1) Fit on every other used sample, evaluate on the interleaved rest:
  // the same motion, independent noise.
  const Figures mixed = FitAndEvaluate(b, even, odd, true);
  Print("interleaved (fit even, evaluate odd)", mixed);
  Record("broad_interleaved", mixed);
  // (2) Fit on one half of the trial, evaluate on the other (both ways).
  const Figures ab = FitAndEvaluate(b, first, second, false);
  const Figures ba = FitAndEvaluate(b, second, first, false);
  Print("fit first half, evaluate second", ab);
  Print("fit second half, evaluate first", ba);
  Record("broad_first_to_second", ab);
  Record("broad_second_to_first", ba);

  for (const Figures* h : {&mixed, &ab, &ba}) {
    // What known attitudes buy: the compensated vector follows the rotated
    // field better than with Li–Griffiths (whose frame is the sensor's own).
    // (Not better than raw in every split: the data are factory-calibrated
    // and the indoor field is not uniform, so fitting the first half moves the
    // vector residual on the second from 1861 nT raw to 2309 nT; printed.)
    EXPECT_LE(h->robust_vector, h->lg_vector);
    // The geometric refinement of the attitude-free fit does not undo its start.
    EXPECT_LE(h->ellipsoid_norm, h->lg_norm);
  }
  // On |B| alone and the same motion (interleaved), Li–Griffiths is slightly
  // ahead (1.90 % against 1.95 %): it fits exactly that quantity, while the
  // known-attitude fit also has to explain a field direction that varies over
  // the lab; reported, not asserted.
  // Across halves the attitude-free fit extrapolates to orientations it did
  // not see; the known-attitude fit does not depend on that coverage.
  EXPECT_LE(std::max(ab.robust_norm, ba.robust_norm), std::max(ab.lg_norm, ba.lg_norm));
}

}  // namespace
}  // namespace magcal
