#include "magcal/estimate/calibrate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <exception>
#include <future>
#include <string>
#include <unordered_map>
#include <utility>

#include "acquisition_checks.h"
#include "held_out.h"
#include "magcal/calib/metrics.h"
#include "magcal/calib/staged.h"
#include "magcal/common/angles.h"
#include "magcal/common/error.h"
#include "magcal/estimate/coverage.h"
#include "magcal/estimate/ellipsoid.h"
#include "magcal/estimate/fit_data.h"
#include "magcal/estimate/linear.h"
#include "magcal/estimate/noise_model.h"
#include "magcal/estimate/quality_gates.h"
#include "magcal/estimate/robust.h"
#include "magcal/estimate/staged_std.h"
#include "magcal/estimate/sweep_summary.h"

namespace magcal {
namespace {

using detail::CheckChannels;
using detail::FindFlatExtremes;

/// At most this many rows feed the coverage measure (an even stride): 20 000
/// directions hit every cell the full set hits, at a fraction of the cost.
constexpr std::size_t kCoverageRows = 20000;
constexpr double kOutlierThreshold = 5.0;
/// From this many rows on, independent parts of a calibration run on a second thread.
constexpr std::size_t kRowsForASecondThread = 20000;

[[noreturn]] void Unusable(const std::string& sentence) {
  throw Error(ErrorKind::kUnprocessable, sentence);
}

/// `work()` on a second thread when `beside`, else at once on this one.
template <typename F>
auto RunBeside(bool beside, F work) -> std::future<decltype(work())> {
  if (beside) return std::async(std::launch::async, std::move(work));
  std::promise<decltype(work())> done;
  try {
    done.set_value(work());
  } catch (...) {
    done.set_exception(std::current_exception());
  }
  return done.get_future();
}

/// The sweeps of each kind and the static samples among the rows.
void CountSegments(const SampleTable& table, const std::vector<std::size_t>& rows, GateInputs& gi) {
  std::unordered_map<int, SegmentKind> kinds;
  for (const Segment& s : table.segments) kinds[s.id] = s.kind;
  std::unordered_map<int, bool> seen;
  int last_id = 0;
  bool have_last = false;
  SegmentKind k = SegmentKind::kStatic;
  for (const std::size_t i : rows) {
    const int id = table.rows[i].segment;
    const bool same = have_last && id == last_id;  // rows of a segment are normally contiguous
    if (!same) k = kinds.at(id);
    last_id = id;
    have_last = true;
    if (k == SegmentKind::kStatic) {
      ++gi.static_samples;
      continue;
    }
    if (same) continue;  // a sweep already seen
    if (!seen.emplace(id, true).second) continue;
    if (k == SegmentKind::kRollSweep) ++gi.roll_sweeps;
    if (k == SegmentKind::kYawSweep) ++gi.yaw_sweeps;
    if (k == SegmentKind::kPitchSweep) ++gi.pitch_sweeps;
  }
}

double Coverage(const SampleTable& table, const std::vector<std::size_t>& rows,
                const Eigen::Vector3d& b_nse) {
  const std::size_t stride = rows.size() / kCoverageRows + 1;
  std::vector<Eigen::Vector3d> dirs;
  BodyFieldEvaluator body(b_nse);
  for (std::size_t k = 0; k < rows.size(); k += stride) dirs.push_back(body(table.rows[rows[k]]));
  return SphereCoverage(dirs);
}

double RelativeStd(const Eigen::Matrix3d& m_std, const Eigen::Vector3d& c_std,
                   const SensorModel& model, double f) {
  const double gain = model.matrix.rowwise().norm().mean();
  return std::max(m_std.maxCoeff() / gain, c_std.maxCoeff() / (gain * f));
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return RadToDeg(std::atan2(a.cross(b).norm(), a.dot(b)));
}

void CheckInput(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                Method method) {
  std::string why;
  if (!in.limits.IsValid(&why)) Unusable("quality gate limits: " + why);
  const double f = in.reference.total_nT();
  if (!in.reference.nse_nT.allFinite() || !(f > 1000.0) || f > 1.0e6) {
    Unusable("the reference field must be a finite field of 1000 to 1 000 000 nT");
  }
  if (fit_rows.size() < 12) {
    Unusable("at least 12 samples in segments of role \"fit\" are needed, got " +
             std::to_string(fit_rows.size()));
  }
  if (method != Method::kEllipsoid && !in.table.attitudes_known) {
    Unusable(std::string("method \"") + std::string(ToString(method)) +
             "\" needs turntable attitudes, but the samples have none; send yaw_deg, pitch_deg "
             "and roll_deg, or use method \"ellipsoid\"");
  }
  for (const char* name : {"nominal_gain", "nominal_zero"}) {
    const auto& v = std::string(name) == "nominal_gain" ? in.nominal_gain : in.nominal_zero;
    if (v && !v->allFinite()) Unusable(std::string(name) + " must be finite");
  }
  if (in.nominal_gain && !(in.nominal_gain->minCoeff() > 0.0)) {
    Unusable("nominal_gain must be positive on every axis");
  }
}

/// The sweep summaries of rows under the service's outlier rule.
SweepSummaries Summarise(const SampleTable& table, const std::vector<std::size_t>& rows) {
  SweepSummaryOptions so;
  so.outlier_threshold = kOutlierThreshold;
  return SummariseSweeps(table, rows, so);
}

/// The service's robust fit: the method itself, and the paper method's noise
/// model. `sums`: Summarise(fit_rows), moved in and given back in the result.
RobustFit ServiceRobustFit(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                           SweepSummaries& sums, const SensorModel& start,
                           std::optional<double> angle_sigma_rad) {
  RobustOptions ro;
  ro.estimate_pitch_zero = in.estimate_pitch_zero;
  ro.outlier_threshold = kOutlierThreshold;
  ro.angle_sigma_rad = angle_sigma_rad;
  RobustFit r = FitRobustOnSummaries(in.table, fit_rows, std::move(sums), in.reference, start, ro);
  sums = std::move(r.summaries);
  return r;
}

/// Method ellipsoid; returns the radial noise (nT) the held-out data are judged by.
double FitEllipsoidMethod(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                          CalibrationOutcome& out, GateInputs& gi) {
  const double f = in.reference.total_nT();
  std::vector<Eigen::Vector3d> v;
  v.reserve(fit_rows.size());
  for (const std::size_t i : fit_rows) v.push_back(in.table.rows[i].v);
  const EllipsoidResult e = FitEllipsoidRefined(v, f);
  out.model = e.model;
  out.matrix_std = e.matrix_std;
  out.offset_std = e.offset_std;
  // Radial noise in nT back to output units through the mean gain.
  out.noise_estimate = e.noise_sigma_nT * e.model.matrix.rowwise().norm().mean();
  out.samples_used = e.samples_used;
  out.outliers_rejected = e.outliers;
  out.solver = e.solver;
  gi.residual_ratio = e.residual_ratio;
  gi.noise_from_sweeps = false;
  gi.sphere_coverage = e.sphere_coverage;
  gi.parameter_std_evaluated = true;
  if (e.matrix_std && e.offset_std) {
    gi.relative_parameter_std = RelativeStd(*e.matrix_std, *e.offset_std, e.model, f);
  }
  return e.noise_sigma_nT;
}

/// The paper method's parameter std: the staged method has no covariance, so
/// resampled under the run's noise model, taken about the robust fit (which also
/// estimates the field direction and the pitch zero). About the staged solution
/// its own misfit reads as turntable scatter (M12 35x in scenario A); about the
/// least-squares model too many samples read as spikes (scenario B,
/// docs/estimators.md).
void BootstrapPaperStd(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                       const RobustFit& best, const SweepSummaries& sums, double sigma,
                       CalibrationOutcome& out, GateInputs& gi) {
  const SampleTable& table = in.table;
  ScatterModel about_best;
  about_best.model = best.model;
  about_best.b_nse_nT = best.field.nse_nT;
  about_best.pitch_zero_rad = best.pitch_zero_rad;
  about_best.sigma = sigma;
  about_best.angle_sigma_rad = best.angle_sigma_rad;
  about_best.refit = true;  // the robust fit of these same data
  about_best.refit_pitch_zero = in.estimate_pitch_zero;
  std::vector<std::size_t> spikes;
  SplitOutliers(sums.other_rows, Distances(table, sums, sums.other_rows, about_best).sample,
                kOutlierThreshold, nullptr, &spikes);
  spikes.insert(spikes.end(), sums.rejected_rows.begin(), sums.rejected_rows.end());
  StagedNoise noise{sigma, best.angle_sigma_rad, {}, 0.0};
  BodyFieldEvaluator body(best.field.nse_nT);
  const double a0_deg = RadToDeg(best.pitch_zero_rad);
  for (const std::size_t i : spikes) {
    noise.outlier_residuals.push_back(table.rows[i].v -
                                      best.model.Predict(body(table.rows[i], a0_deg)));
  }
  noise.outlier_rate = static_cast<double>(spikes.size()) / static_cast<double>(fit_rows.size());
  const std::optional<StagedStd> bs =
      BootstrapStagedStd(table, in.reference, {best.model, best.field, a0_deg}, noise);
  gi.parameter_std_evaluated = true;
  if (bs) {
    out.matrix_std = bs->matrix_std;
    out.offset_std = bs->offset_std;
    gi.relative_parameter_std =
        RelativeStd(bs->matrix_std, bs->offset_std, out.model, in.reference.total_nT());
  }
}

/// A declared σ_angle against the data, for the angle_sigma gate.
void TakeAngleSigmaCheck(const AngleSigmaCheck& c, CalibrationOutcome& out, GateInputs& gi) {
  out.angle_sigma_estimated_deg = RadToDeg(c.estimate_rad);
  gi.angle_sigma_estimated_deg = out.angle_sigma_estimated_deg;
  gi.angle_sigma_settings = c.settings;
  gi.angle_sigma_above_median = c.above_median;
}

/// Methods paper and linear (out.model set): graded against the same model-free
/// noise and the same combined noise model the robust method uses.
void GradeLinearOrPaper(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                        Method method, const LinearFit& lin, std::optional<double> angle_sigma_rad,
                        SweepSummaries& sums, CalibrationOutcome& out, GateInputs& gi,
                        ScatterModel& sm) {
  const SampleTable& table = in.table;
  double sigma = sums.noise_sigma;
  gi.noise_from_sweeps = sigma > 0.0;
  if (!(sigma > 0.0)) {
    std::vector<double> r;
    BodyFieldEvaluator body(in.reference.nse_nT);
    for (const std::size_t i : sums.other_rows) {
      const Eigen::Vector3d e = table.rows[i].v - out.model.Predict(body(table.rows[i]));
      r.insert(r.end(), {e(0), e(1), e(2)});
    }
    sigma = std::max(RobustSigma(r), 1e-15);
  }
  sm.model = out.model;
  sm.b_nse_nT = in.reference.nse_nT;
  sm.sigma = sigma;
  sm.angle_sigma_rad =
      angle_sigma_rad ? *angle_sigma_rad : EstimateAngleSigma(table, sums, sums.other_rows, sm);
  if (angle_sigma_rad)
    TakeAngleSigmaCheck(CheckDeclaredAngleSigma(table, sums, sums.other_rows, sm), out, gi);
  const ScatterDistances d = Distances(table, sums, sums.other_rows, sm);
  std::vector<std::size_t> kept, rejected;
  SplitOutliers(sums.other_rows, d.sample, kOutlierThreshold, &kept, &rejected);
  ScatterDistances dk;
  dk.sweep = d.sweep;
  for (const double x : d.sample) {
    if (x <= kOutlierThreshold * kOutlierThreshold) dk.sample.push_back(x);
  }
  gi.residual_ratio = CombinedResidualRatio(dk, 12);
  if (method == Method::kPaper) {
    const RobustFit best = ServiceRobustFit(in, fit_rows, sums, lin.model, angle_sigma_rad);
    BootstrapPaperStd(in, fit_rows, best, sums, sigma, out, gi);
  }
  const std::size_t outliers = rejected.size() + sums.rejected_rows.size();
  out.noise_estimate = sigma;
  out.outliers_rejected = outliers;
  out.samples_used = fit_rows.size() - outliers;
}

/// The attitude methods (robust, paper, linear) and their coverage and counts;
/// `sums`: Summarise(fit_rows).
void FitAttitudeMethod(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                       Method method, const LinearFit& lin, SweepSummaries& sums,
                       std::optional<double> angle_sigma_rad, CalibrationOutcome& out,
                       GateInputs& gi, ScatterModel& sm) {
  const SampleTable& table = in.table;
  const double f = in.reference.total_nT();
  if (method == Method::kRobust) {
    const RobustFit r = ServiceRobustFit(in, fit_rows, sums, lin.model, angle_sigma_rad);
    out.model = r.model;
    out.reference_used = r.field;
    out.inclination_deg = RadToDeg(r.inclination_rad);
    out.declination_deg = RadToDeg(r.declination_rad);
    if (in.estimate_pitch_zero) {
      out.pitch_zero_deg = RadToDeg(r.pitch_zero_rad);
      gi.pitch_zero_deg = out.pitch_zero_deg;
    }
    out.matrix_std = r.matrix_std;
    out.offset_std = r.offset_std;
    out.parameter_covariance = r.covariance;
    out.noise_estimate = r.noise_sigma;
    out.samples_used = r.samples_used;
    out.outliers_rejected = r.outliers;
    out.solver = r.solver;
    gi.residual_ratio = r.scatter_ratio;
    gi.noise_from_sweeps = r.noise_from_sweeps;
    gi.parameter_std_evaluated = true;
    if (r.matrix_std && r.offset_std) {
      gi.relative_parameter_std = RelativeStd(*r.matrix_std, *r.offset_std, r.model, f);
    }
    gi.field_direction_deviation_deg = AngleDeg(r.field.nse_nT, in.reference.nse_nT);
    sm.pitch_zero_rad = r.pitch_zero_rad;
    sm.angle_sigma_rad = r.angle_sigma_rad;
    if (r.declared_angle_sigma_check) TakeAngleSigmaCheck(*r.declared_angle_sigma_check, out, gi);
  } else {
    if (method == Method::kPaper) {
      out.model = calib::SolveStaged(table, in.reference).model;
    } else {
      out.model = lin.model;
      out.matrix_std = lin.matrix_std;
      out.offset_std = lin.offset_std;
      out.parameter_covariance = lin.covariance;
      gi.parameter_std_evaluated = true;
      gi.relative_parameter_std = RelativeStd(lin.matrix_std, lin.offset_std, lin.model, f);
    }
    GradeLinearOrPaper(in, fit_rows, method, lin, angle_sigma_rad, sums, out, gi, sm);
  }
  gi.sphere_coverage = Coverage(table, fit_rows, out.reference_used.nse_nT);
  CountSegments(table, fit_rows, gi);
  sm.model = out.model;
  sm.b_nse_nT = out.reference_used.nse_nT;
  sm.sigma = out.noise_estimate;
}

/// Figures on held-out data when there are any (docs/spec/model.md §9), over the inliers
/// by the fit's own outlier rule; the outliers are counted beside.
/// `fit_sums`, `checked_sums`: Summarise() of the fit and of the checked rows (attitude
/// methods only).
void Evaluate(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
              const std::vector<std::size_t>& validate_rows, Method method, const ScatterModel& sm,
              const SweepSummaries* fit_sums, const SweepSummaries* checked_sums,
              double ellipsoid_sigma_nT, CalibrationOutcome& out, GateInputs& gi) {
  const SampleTable& table = in.table;
  const double f = in.reference.total_nT();
  const bool attitudes = table.attitudes_known && method != Method::kEllipsoid;
  const std::vector<std::size_t> eval_rows =
      detail::ChooseEvaluation(table, fit_rows, validate_rows, attitudes, &out.evaluated_on);
  const bool held_out = !validate_rows.empty();
  const std::vector<std::size_t>& checked = held_out ? validate_rows : fit_rows;
  detail::HeldOut h;
  if (attitudes) {
    // Held-out data carry the fit's parameter error too; the fit rows do not (it is
    // fitted to them, and their ratio takes the parameters off its degrees of freedom).
    Eigen::MatrixXd cov;
    if (held_out) {
      const int params = method != Method::kRobust ? 12 : in.estimate_pitch_zero ? 15 : 14;
      cov = FitParameterCovariance(table, *fit_sums, fit_sums->other_rows, sm, params)
                .value_or(Eigen::MatrixXd());
    }
    h = detail::CheckHeldOut(table, checked.size(), *checked_sums, sm, cov, kOutlierThreshold);
  } else {
    // Attitude-free: radial errors against the ellipsoid's radial noise.
    h.outlier.assign(table.rows.size(), 0);
    const Compensator comp(out.model);
    const double sigma_nT = ellipsoid_sigma_nT > 0.0 ? ellipsoid_sigma_nT : 1e-12;
    double ss = 0.0;
    std::size_t n = 0;
    for (const std::size_t i : checked) {
      const double e = comp.Apply(table.rows[i].v).norm() - f;
      if (std::abs(e) > kOutlierThreshold * sigma_nT) {
        h.outlier[i] = 1;
        ++h.outliers;
        continue;
      }
      ss += e * e;
      ++n;
    }
    h.ratio = n > 0 ? std::sqrt(ss / static_cast<double>(n)) / sigma_nT : 0.0;
  }
  std::vector<std::size_t> eval_inliers;
  for (const std::size_t i : eval_rows) {
    if (h.outlier[i] == 0) eval_inliers.push_back(i);
  }
  out.evaluation_samples = eval_inliers.size();
  out.evaluation_outliers = eval_rows.size() - eval_inliers.size();
  const SensorModel before = calib::PerAxisConversion(out.model);
  using detail::FiguresOver;
  const detail::Figures a =
      FiguresOver(table, eval_inliers, out.model, out.reference_used, attitudes);
  const detail::Figures b = FiguresOver(table, eval_inliers, before, out.reference_used, attitudes);
  out.field_error_after_nT = a.field;
  out.field_error_before_nT = b.field;
  if (attitudes) {
    out.roll_error_after_deg = a.roll;
    out.roll_error_before_deg = b.roll;
  }
  if (held_out) {
    gi.validation_evaluated = true;
    gi.validation_ratio = h.ratio;
    gi.validation_samples = checked.size();
    gi.validation_outliers = h.outliers;
  }
}

}  // namespace

CalibrationOutcome Calibrate(const CalibrationInput& in) {
  const SampleTable& table = in.table;
  const Method method = ResolveMethod(in.method, table.attitudes_known);
  const std::vector<std::size_t> fit_rows = RowsWithRole(table, SegmentRole::kFit);
  CheckInput(in, fit_rows, method);
  RequireFinite(table, fit_rows);
  const std::vector<std::size_t> validate_rows = RowsWithRole(table, SegmentRole::kValidate);
  RequireFinite(table, validate_rows);
  detail::CheckSweepsTurn(table);

  CalibrationOutcome out;
  out.method_used = method;
  out.temperature = TemperatureOver(table, fit_rows);
  GateInputs gi;
  CheckChannels(in, fit_rows, validate_rows, method, gi);
  out.reference_used = in.reference;
  gi.attitudes_known = table.attitudes_known;
  gi.nominal_gain = in.nominal_gain;
  gi.nominal_zero = in.nominal_zero;
  gi.reference_total_nT = in.reference.total_nT();
  gi.total_from_scalar = in.total_from_scalar;
  gi.samples = fit_rows.size();
  gi.right_handed_axes = in.right_handed_axes;
  std::optional<double> angle_sigma_rad;
  if (in.angle_sigma_deg) angle_sigma_rad = DegToRad(*in.angle_sigma_deg);
  out.angle_sigma_declared = angle_sigma_rad.has_value();
  // The noise model the held-out data are judged by (attitude methods).
  ScatterModel sm;
  double ellipsoid_sigma_nT = 0.0;
  SweepSummaries fit_sums;                    // attitude methods
  std::future<SweepSummaries> validate_sums;  // attitude methods with held-out rows
  if (method == Method::kEllipsoid) {
    ellipsoid_sigma_nT = FitEllipsoidMethod(in, fit_rows, out, gi);
  } else {
    // The linear start and the held-out summaries do not depend on the fit
    // summaries: made beside them, on a second thread for a large run.
    std::promise<LinearFit> lin;
    std::future<LinearFit> lin_done = lin.get_future();
    validate_sums = RunBeside(fit_rows.size() + validate_rows.size() >= kRowsForASecondThread, [&] {
      try {
        lin.set_value(FitLinear(table, fit_rows, in.reference.nse_nT));
      } catch (...) {
        lin.set_exception(std::current_exception());
      }
      return validate_rows.empty() ? SweepSummaries{} : Summarise(table, validate_rows);
    });
    fit_sums = Summarise(table, fit_rows);
    FitAttitudeMethod(in, fit_rows, method, lin_done.get(), fit_sums, angle_sigma_rad, out, gi, sm);
  }
  out.angle_sigma_deg = RadToDeg(sm.angle_sigma_rad);
  out.staged = StagedParameters::FromModel(out.model);
  gi.model = out.model;
  gi.noise_estimate = out.noise_estimate;
  gi.angle_sigma_deg = out.angle_sigma_deg;
  gi.angle_sigma_declared = out.angle_sigma_declared;
  gi.outliers = out.outliers_rejected;
  gi.table_samples = table.rows.size();
  FindFlatExtremes(table, out.noise_estimate, gi);
  gi.solver = out.solver;
  SweepSummaries held_out_sums;
  if (method != Method::kEllipsoid) held_out_sums = validate_sums.get();
  const SweepSummaries* checked_sums = validate_rows.empty() ? &fit_sums : &held_out_sums;
  Evaluate(in, fit_rows, validate_rows, method, sm, &fit_sums, checked_sums, ellipsoid_sigma_nT,
           out, gi);
  out.quality = EvaluateGates(gi, in.limits);
  return out;
}

}  // namespace magcal
