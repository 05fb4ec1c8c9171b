#include "magcal/estimate/calibrate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "magcal/calib/metrics.h"
#include "magcal/calib/staged.h"
#include "magcal/common/angles.h"
#include "magcal/common/error.h"
#include "magcal/estimate/coverage.h"
#include "magcal/estimate/ellipsoid.h"
#include "magcal/estimate/fit_data.h"
#include "magcal/estimate/linear.h"
#include "magcal/estimate/quality_gates.h"
#include "magcal/estimate/robust.h"
#include "magcal/estimate/sweep_summary.h"

namespace magcal {
namespace {

/// At most this many rows feed the coverage measure (an even stride): 20 000
/// directions hit every cell the full set hits, at a fraction of the cost.
constexpr std::size_t kCoverageRows = 20000;
constexpr double kOutlierThreshold = 5.0;

[[noreturn]] void Unusable(const std::string& sentence) {
  throw Error(ErrorKind::kUnprocessable, sentence);
}

struct Counts {
  int roll = 0, yaw = 0, pitch = 0;
  std::size_t statics = 0;
};

Counts CountSegments(const SampleTable& table, const std::vector<std::size_t>& rows) {
  std::unordered_map<int, SegmentKind> kinds;
  for (const Segment& s : table.segments) kinds[s.id] = s.kind;
  Counts c;
  std::unordered_map<int, bool> seen;
  for (const std::size_t i : rows) {
    const int id = table.rows[i].segment;
    const SegmentKind k = kinds.at(id);
    if (k == SegmentKind::kStatic) {
      ++c.statics;
      continue;
    }
    if (!seen.emplace(id, true).second) continue;
    if (k == SegmentKind::kRollSweep) ++c.roll;
    if (k == SegmentKind::kYawSweep) ++c.yaw;
    if (k == SegmentKind::kPitchSweep) ++c.pitch;
  }
  return c;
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

ErrorStats ToStats(const calib::ErrorStats& s) { return {s.rms, s.max_abs}; }

/// The evaluation set: validate statics, else all validate rows, else the fit
/// statics, else all fit rows (MODEL.md §9: held-out data when there are any).
calib::EvaluationSelection ChooseEvaluation(const SampleTable& table, std::string* evaluated_on) {
  bool validate = false, validate_static = false, fit_static = false;
  for (const Segment& s : table.segments) {
    const bool st = s.kind == SegmentKind::kStatic;
    if (s.role == SegmentRole::kValidate) {
      validate = true;
      validate_static = validate_static || st;
    } else {
      fit_static = fit_static || st;
    }
  }
  *evaluated_on = validate ? "validate" : "fit";
  calib::EvaluationSelection sel;
  sel.role = validate ? SegmentRole::kValidate : SegmentRole::kFit;
  sel.kind = (validate ? validate_static : fit_static) ? std::optional(SegmentKind::kStatic)
                                                       : std::nullopt;
  return sel;
}

/// Field-magnitude error of a model over rows (no attitudes needed).
ErrorStats FieldErrorOver(const SampleTable& table, const std::vector<std::size_t>& rows,
                          const SensorModel& model, double f) {
  const Compensator comp(model);
  double ss = 0.0, mx = 0.0;
  for (const std::size_t i : rows) {
    const double e = comp.Apply(table.rows[i].v).norm() - f;
    ss += e * e;
    mx = std::max(mx, std::abs(e));
  }
  return {rows.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(rows.size())), mx};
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

}  // namespace

std::string_view ToString(Method method) {
  switch (method) {
    case Method::kPaper:
      return "paper";
    case Method::kLinear:
      return "linear";
    case Method::kRobust:
      return "robust";
    case Method::kEllipsoid:
      return "ellipsoid";
    case Method::kAuto:
      return "auto";
  }
  return "auto";
}

std::optional<Method> ParseMethod(std::string_view text) {
  for (Method m :
       {Method::kPaper, Method::kLinear, Method::kRobust, Method::kEllipsoid, Method::kAuto}) {
    if (ToString(m) == text) return m;
  }
  return std::nullopt;
}

Method ResolveMethod(Method requested, bool attitudes_known) {
  if (requested != Method::kAuto) return requested;
  return attitudes_known ? Method::kRobust : Method::kEllipsoid;
}

bool GateLimits::IsValid(std::string* why) const {
  struct Check {
    const char* name;
    double value;
    double lo, hi;
  };
  const Check checks[] = {
      {"max_residual_ratio", max_residual_ratio, 0.0, 1e9},
      {"min_reciprocal_condition", min_reciprocal_condition, 0.0, 1.0},
      {"max_relative_parameter_std", max_relative_parameter_std, 0.0, 1e9},
      {"min_sphere_coverage", min_sphere_coverage, 0.0, 1.0},
      {"max_outlier_fraction", max_outlier_fraction, 0.0, 1.0},
      {"max_gain_deviation", max_gain_deviation, 0.0, 1e9},
      {"max_offset_nT", max_offset_nT, 0.0, 1e12},
      {"max_field_magnitude_deviation_nT", max_field_magnitude_deviation_nT, 0.0, 1e12},
      {"max_field_direction_deviation_deg", max_field_direction_deviation_deg, 0.0, 180.0},
  };
  for (const Check& c : checks) {
    if (!std::isfinite(c.value) || c.value < c.lo || c.value > c.hi) {
      if (why != nullptr) {
        *why = std::string(c.name) + " must be a number from " + std::to_string(c.lo) + " to " +
               std::to_string(c.hi);
      }
      return false;
    }
  }
  return true;
}

CalibrationOutcome Calibrate(const CalibrationInput& in) {
  const SampleTable& table = in.table;
  const Method method = ResolveMethod(in.method, table.attitudes_known);
  const std::vector<std::size_t> fit_rows = RowsWithRole(table, SegmentRole::kFit);
  CheckInput(in, fit_rows, method);
  RequireFinite(table, fit_rows);
  const std::vector<std::size_t> validate_rows = RowsWithRole(table, SegmentRole::kValidate);
  RequireFinite(table, validate_rows);
  const double f = in.reference.total_nT();

  CalibrationOutcome out;
  out.method_used = method;
  out.reference_used = in.reference;
  GateInputs gi;
  gi.attitudes_known = table.attitudes_known;
  gi.nominal_gain = in.nominal_gain;
  gi.nominal_zero = in.nominal_zero;
  gi.reference_total_nT = f;
  gi.total_from_scalar = in.total_from_scalar;
  gi.samples = fit_rows.size();

  if (method == Method::kEllipsoid) {
    std::vector<Eigen::Vector3d> v;
    v.reserve(fit_rows.size());
    for (const std::size_t i : fit_rows) v.push_back(table.rows[i].v);
    const EllipsoidResult e = FitEllipsoidRefined(v, f);
    out.model = e.model;
    out.matrix_std = e.matrix_std;
    out.offset_std = e.offset_std;
    // Radial noise in nT back to output units through the mean gain.
    out.noise_estimate = e.noise_sigma_nT * e.model.matrix.rowwise().norm().mean();
    out.samples_used = e.samples_used;
    out.outliers_rejected = e.outliers;
    gi.residual_ratio = e.residual_ratio;
    gi.noise_from_sweeps = false;
    gi.sphere_coverage = e.sphere_coverage;
    gi.parameter_std_evaluated = true;
    if (e.matrix_std && e.offset_std) {
      gi.relative_parameter_std = RelativeStd(*e.matrix_std, *e.offset_std, e.model, f);
    }
  } else {
    const LinearFit lin = FitLinear(table, fit_rows, in.reference.nse_nT);
    if (method == Method::kRobust) {
      RobustOptions ro;
      ro.estimate_pitch_zero = in.estimate_pitch_zero;
      ro.outlier_threshold = kOutlierThreshold;
      const RobustFit r = FitRobust(table, fit_rows, in.reference, lin.model, ro);
      out.model = r.model;
      out.reference_used = r.field;
      out.inclination_deg = RadToDeg(r.inclination_rad);
      out.declination_deg = RadToDeg(r.declination_rad);
      if (in.estimate_pitch_zero) out.pitch_zero_deg = RadToDeg(r.pitch_zero_rad);
      out.matrix_std = r.matrix_std;
      out.offset_std = r.offset_std;
      out.noise_estimate = r.noise_sigma;
      out.samples_used = r.samples_used;
      out.outliers_rejected = r.outliers;
      gi.residual_ratio = r.sample_residual_ratio;
      gi.noise_from_sweeps = r.noise_from_sweeps;
      gi.parameter_std_evaluated = true;
      if (r.matrix_std && r.offset_std) {
        gi.relative_parameter_std = RelativeStd(*r.matrix_std, *r.offset_std, r.model, f);
      }
      gi.field_direction_deviation_deg = AngleDeg(r.field.nse_nT, in.reference.nse_nT);
    } else {
      if (method == Method::kPaper) {
        out.model = calib::SolveStaged(table, in.reference).model;
      } else {
        out.model = lin.model;
        out.matrix_std = lin.matrix_std;
        out.offset_std = lin.offset_std;
        gi.parameter_std_evaluated = true;
        gi.relative_parameter_std = RelativeStd(lin.matrix_std, lin.offset_std, lin.model, f);
      }
      // Grade against the same model-free noise the robust method uses.
      SweepSummaryOptions so;
      so.outlier_threshold = kOutlierThreshold;
      const SweepSummaries sums = SummariseSweeps(table, fit_rows, so);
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
      std::size_t outliers = 0;
      const double ratio = ResidualRatio(table, sums, out.model, in.reference.nse_nT, sigma,
                                         kOutlierThreshold, &outliers);
      std::size_t m = 9 * sums.sweeps.size() +
                      3 * (sums.other_rows.size() - std::min(sums.other_rows.size(), outliers));
      const double chi2 = ratio * ratio * static_cast<double>(m > 12 ? m - 12 : 0);
      const double dof = static_cast<double>(sums.harmonic_dof) + static_cast<double>(m) - 12.0;
      gi.residual_ratio =
          dof > 0.0 ? std::sqrt((sums.harmonic_residual_ss / (sigma * sigma) + chi2) / dof) : 0.0;
      out.noise_estimate = sigma;
      out.outliers_rejected = outliers;
      out.samples_used = fit_rows.size() - outliers;
    }
    gi.sphere_coverage = Coverage(table, fit_rows, out.reference_used.nse_nT);
    const Counts counts = CountSegments(table, fit_rows);
    gi.roll_sweeps = counts.roll;
    gi.yaw_sweeps = counts.yaw;
    gi.pitch_sweeps = counts.pitch;
    gi.static_samples = counts.statics;
  }
  out.staged = StagedParameters::FromModel(out.model);
  gi.model = out.model;
  gi.noise_estimate = out.noise_estimate;
  gi.outliers = out.outliers_rejected;
  out.quality = EvaluateGates(gi, in.limits);

  // Figures on held-out data when there are any (MODEL.md §9).
  const SensorModel before = calib::PerAxisConversion(out.model);
  if (table.attitudes_known && method != Method::kEllipsoid) {
    const calib::EvaluationSelection sel = ChooseEvaluation(table, &out.evaluated_on);
    const calib::Evaluation a = calib::Evaluate(table, out.model, out.reference_used, sel);
    const calib::Evaluation b = calib::Evaluate(table, before, out.reference_used, sel);
    out.field_error_after_nT = ToStats(a.field_nT);
    out.field_error_before_nT = ToStats(b.field_nT);
    out.roll_error_after_deg = ToStats(a.roll_deg);
    out.roll_error_before_deg = ToStats(b.roll_deg);
  } else {
    const bool validate = !validate_rows.empty();
    out.evaluated_on = validate ? "validate" : "fit";
    const std::vector<std::size_t>& rows = validate ? validate_rows : fit_rows;
    out.field_error_after_nT = FieldErrorOver(table, rows, out.model, f);
    out.field_error_before_nT = FieldErrorOver(table, rows, before, f);
  }
  return out;
}

}  // namespace magcal
