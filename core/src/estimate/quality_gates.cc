#include "magcal/estimate/quality_gates.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

namespace magcal {
namespace {

constexpr const char* kAxisNames[3] = {"X", "Y", "Z"};

/// printf-style formatting into a std::string (sentences only); the format
/// attribute lets the compiler check every call's arguments.
__attribute__((format(printf, 1, 2))) std::string Format(const char* fmt, ...) {
  char buf[768];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

Gate Make(const char* name, bool passed, double value, double limit, std::string reason) {
  return Gate{name, passed, value, limit, std::move(reason), true};
}

// A gate whose value is reported but not held against its limit.
Gate NotJudged(const char* name, double value, double limit, std::string reason) {
  return Gate{name, true, value, limit, std::move(reason), false};
}

std::string NoiseModelText(const GateInputs& in) {
  const char* source = in.noise_from_sweeps ? "the model-free sweep harmonics"
                                            : "the spread of the fit residuals themselves";
  return Format("sensor noise %.3g output units (from %s) and turntable angle scatter %.3f° (%s)",
                in.noise_estimate, source, in.angle_sigma_deg,
                in.angle_sigma_declared ? "as declared" : "estimated from the data");
}

Gate ResidualGate(const GateInputs& in, const GateLimits& l) {
  const bool ok = in.residual_ratio <= l.max_residual_ratio;
  const std::string noise = NoiseModelText(in);
  if (ok) {
    return Make("residual_rms", true, in.residual_ratio, l.max_residual_ratio,
                Format("The fit residuals are %.2f times the expected scatter (%s), within the "
                       "limit of %.2f.",
                       in.residual_ratio, noise.c_str(), l.max_residual_ratio));
  }
  return Make(
      "residual_rms", false, in.residual_ratio, l.max_residual_ratio,
      Format("The fit residuals are %.2f times the expected scatter (%s; limit %.2f): the "
             "sensor model does not explain the data. Look for a magnetised object or steel "
             "near the turntable (interference makes the field differ from the reference and "
             "vary over the table), turntable angles that differ from the recorded ones (an "
             "encoder scale or zero error, angle columns in the wrong order), a clipped or "
             "drifting output; then repeat the run.",
             in.residual_ratio, noise.c_str(), l.max_residual_ratio));
}

/// Names the likely wiring fault of a mirrored matrix: its rows, normalised,
/// are close to a signed permutation for a sensor mounted square to the table.
std::string MirrorCause(const Eigen::Matrix3d& m) {
  int col[3];
  double sign[3];
  for (int i = 0; i < 3; ++i) {
    Eigen::Index j = 0;
    m.row(i).cwiseAbs().maxCoeff(&j);
    col[i] = static_cast<int>(j);
    sign[i] = m(i, j) < 0.0 ? -1.0 : 1.0;
  }
  const bool permutation = col[0] != col[1] && col[1] != col[2] && col[0] != col[2];
  if (permutation) {
    for (int i = 0; i < 3; ++i) {
      for (int k = i + 1; k < 3; ++k) {
        if (col[i] == k && col[k] == i && col[3 - i - k] == 3 - i - k && sign[i] > 0 &&
            sign[k] > 0) {
          return Format(
              "the %s and %s outputs look swapped (the %s channel follows the field "
              "along %s and the other way round)",
              kAxisNames[i], kAxisNames[k], kAxisNames[i], kAxisNames[k]);
        }
      }
    }
    int flipped = 0, which = 0;
    for (int i = 0; i < 3; ++i) {
      if (col[i] == i && sign[i] < 0) {
        ++flipped;
        which = i;
      }
    }
    if (flipped == 1 && col[0] == 0 && col[1] == 1 && col[2] == 2) {
      return Format(
          "the %s output looks reversed in sign (its wires or its sensing element "
          "mounted the other way round)",
          kAxisNames[which]);
    }
  }
  return "one axis is reversed in sign or two axis outputs are swapped";
}

Gate HandednessGate(const GateInputs& in) {
  const Eigen::Matrix3d& m = in.model.matrix;
  const Eigen::Vector3d n = m.rowwise().norm();
  const double v = n.prod() > 0.0 ? m.determinant() / n.prod() : 0.0;
  const bool ok = in.right_handed_axes ? v > 0.0 : v < 0.0;
  const char* declared = in.right_handed_axes ? "right-handed" : "left-handed";
  if (ok) {
    return Make("handedness", true, v, 0.0,
                Format("The calibrated axes form a %s set, as declared.", declared));
  }
  return Make(
      "handedness", false, v, 0.0,
      Format("The calibrated axes form a %s set, but the station declared %s sensor "
             "axes: %s. Check the axis wiring and the channel order of the data "
             "acquisition against the sensor's drawing, or declare the sensor's axis "
             "convention if it really is %s.",
             in.right_handed_axes ? "left-handed" : "right-handed", declared,
             MirrorCause(m).c_str(), in.right_handed_axes ? "left-handed" : "right-handed"));
}

Gate ConvergedGate(const GateInputs& in) {
  const SolverSummary& s = *in.solver;
  const double its = static_cast<double>(s.iterations);
  const char* iterations = s.iterations == 1 ? "iteration" : "iterations";
  if (s.converged) {
    return Make("converged", true, its, 0.0,
                Format("The solver converged after %d %s (cost %.4g to %.4g).", s.iterations,
                       iterations, s.initial_cost, s.final_cost));
  }
  return Make(
      "converged", false, its, 0.0,
      Format("The solver stopped without converging (%s after %d %s): the "
             "parameters are not a minimum of the fit and must not be used. The data "
             "are far from the sensor model (wrong wiring, turntable angle columns in the "
             "wrong order, a wrong reference field, a mostly broken run); check them and "
             "repeat the run.",
             s.termination == "NO_CONVERGENCE" ? "iteration limit reached" : "the solver failed",
             s.iterations, iterations));
}

Gate ValidationGate(const GateInputs& in, const GateLimits& l) {
  const double v = in.validation_ratio;
  if (v <= l.max_validation_ratio) {
    return Make("validation", true, v, l.max_validation_ratio,
                Format("The held-out repetition scatters %.2f times as much about the fitted "
                       "model as its noise model predicts, within the limit of %.2f.",
                       v, l.max_validation_ratio));
  }
  return Make("validation", false, v, l.max_validation_ratio,
              Format("The held-out repetition scatters %.2f times as much about the fitted model "
                     "as its noise model predicts (limit %.2f): the sensor did not behave the "
                     "same in both repetitions. Look for axis outputs swapped or reversed in "
                     "one repetition only, a gain or offset that changed or drifted between the "
                     "repetitions (temperature, supply), or something magnetic moved near the "
                     "turntable; then repeat the run.",
                     v, l.max_validation_ratio));
}

Gate ValidationOutlierGate(const GateInputs& in, const GateLimits& l) {
  const double v = in.validation_samples > 0 ? static_cast<double>(in.validation_outliers) /
                                                   static_cast<double>(in.validation_samples)
                                             : 0.0;
  const double lim = l.max_validation_outlier_fraction;
  if (v <= lim) {
    return Make("validation_outliers", true, v, lim,
                Format("%zu of %zu held-out samples (%.2f %%) are outliers, limit %.1f %%; the "
                       "validation figures leave them out.",
                       in.validation_outliers, in.validation_samples, 100.0 * v, 100.0 * lim));
  }
  return Make("validation_outliers", false, v, lim,
              Format("%.1f %% of the held-out samples are outliers (%zu of %zu, limit %.1f %%): "
                     "look for electrical spikes, a loose connector or vibration during the "
                     "held-out repetition, or a sensor that changed between the repetitions, "
                     "and repeat the run.",
                     100.0 * v, in.validation_outliers, in.validation_samples, 100.0 * lim));
}

Gate ClippingGate(const GateInputs& in, const GateLimits& l) {
  // Every output has one sample on each of its extremes, the extreme itself; a
  // clipped output repeats that value. So the figure is the repeats (samples on
  // the extreme beyond the first), and a few repeats are not judged a clip
  // however small the run: an ADC's quantisation can tie two noisy samples at
  // the top of a sweep, but not kMinClippedRepeats of them.
  constexpr std::size_t kMinClippedRepeats = 3;
  const double lim = l.max_clipped_fraction;
  const std::size_t repeats = in.flat_extreme_samples > 0 ? in.flat_extreme_samples - 1 : 0;
  const double frac = in.table_samples > 0
                          ? static_cast<double>(repeats) / static_cast<double>(in.table_samples)
                          : 0.0;
  const char axis = "XYZ"[in.flat_extreme_axis];
  const char* end = in.flat_extreme_high ? "largest" : "smallest";
  if (frac <= lim || repeats < kMinClippedRepeats) {
    return Make("clipping", true, frac, lim,
                Format("No output sits on a flat extreme (at most %zu further samples repeat the "
                       "%s value of the %c output).",
                       repeats, end, axis));
  }
  return Make("clipping", false, frac, lim,
              Format("%zu further samples (%.1f %%) repeat the %s value of the %c output: it is "
                     "clipped or saturated there. Check that output's range and gain setting (the "
                     "field at the site must stay inside it at every attitude) and the data "
                     "acquisition's input range; then repeat the run.",
                     repeats, 100.0 * frac, end, axis));
}

Gate PitchZeroGate(const GateInputs& in, const GateLimits& l) {
  const double a0 = *in.pitch_zero_deg;
  const double lim = l.max_pitch_zero_deg;
  if (std::abs(a0) <= lim) {
    return Make("pitch_zero", true, std::abs(a0), lim,
                Format("The turntable's pitch zero, estimated from the data, is %.3f°, within "
                       "the limit of %.2f°.",
                       a0, lim));
  }
  return Make("pitch_zero", false, std::abs(a0), lim,
              Format("The turntable's pitch reads %.2f° off its zero (estimated from the data, "
                     "limit %.2f°): the pitch encoder's zero is off, or the sensor sits tilted "
                     "about the pitch axis in its mount. Re-zero the pitch encoder and check the "
                     "mount, then repeat the run.",
                     a0, lim));
}

Gate ConditioningGate(const GateInputs& in, const GateLimits& l) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(in.model.matrix);
  const auto& s = svd.singularValues();
  const double rcond = s(0) > 0.0 ? s(2) / s(0) : 0.0;
  Eigen::Index weakest = 0;
  in.model.matrix.rowwise().norm().minCoeff(&weakest);
  if (rcond >= l.min_reciprocal_condition) {
    return Make("conditioning", true, rcond, l.min_reciprocal_condition,
                Format("The calibrated matrix is well conditioned (reciprocal condition %.3f, "
                       "limit %.3f).",
                       rcond, l.min_reciprocal_condition));
  }
  return Make("conditioning", false, rcond, l.min_reciprocal_condition,
              Format("The calibrated matrix is nearly singular (reciprocal condition %.2g, limit "
                     "%.3f): the %s axis barely responds to the field. Check that channel for a "
                     "stuck, saturated or disconnected output before recalibrating.",
                     rcond, l.min_reciprocal_condition, kAxisNames[weakest]));
}

Gate ParameterStdGate(const GateInputs& in, const GateLimits& l) {
  if (!in.relative_parameter_std) {
    return Make("parameter_std", false, 1.0, l.max_relative_parameter_std,
                "The parameter covariance is rank deficient: some combination of the 12 "
                "parameters is not determined by these data. Record the full protocol (roll "
                "sweeps at several yaws and two pitches, yaw sweeps at several rolls, and the "
                "static attitudes).");
  }
  const double v = *in.relative_parameter_std;
  if (v <= l.max_relative_parameter_std) {
    return Make("parameter_std", true, v, l.max_relative_parameter_std,
                Format("The largest relative parameter standard deviation is %.2g, within the "
                       "limit of %.2g.",
                       v, l.max_relative_parameter_std));
  }
  return Make("parameter_std", false, v, l.max_relative_parameter_std,
              Format("The parameters are poorly determined (largest relative standard deviation "
                     "%.2g, limit %.2g): the data do not constrain the fit. Record more of the "
                     "protocol (more sweeps and static attitudes) or reduce the noise.",
                     v, l.max_relative_parameter_std));
}

Gate CoverageGate(const GateInputs& in, const GateLimits& l) {
  const double v = in.sphere_coverage;
  const std::string what =
      in.attitudes_known
          ? Format("%d roll sweeps, %d yaw sweeps, %d pitch sweeps and %zu static samples",
                   in.roll_sweeps, in.yaw_sweeps, in.pitch_sweeps, in.static_samples)
          : std::string("samples without attitudes");
  if (v >= l.min_sphere_coverage) {
    return Make("coverage", true, v, l.min_sphere_coverage,
                Format("The fit data (%s) turn the field through %.0f %% of the sphere, limit "
                       "%.0f %%.",
                       what.c_str(), 100.0 * v, 100.0 * l.min_sphere_coverage));
  }
  const char* todo = in.attitudes_known
                         ? "Record the missing parts of the protocol: roll sweeps at every yaw "
                           "setting and both pitches, and yaw sweeps at every roll setting."
                         : "Turn the sensor through all orientations (every face up and down, and "
                           "around each axis) while recording.";
  return Make("coverage", false, v, l.min_sphere_coverage,
              Format("The fit data (%s) turn the field through only %.0f %% of the sphere (limit "
                     "%.0f %%), too little to separate all parameters. %s",
                     what.c_str(), 100.0 * v, 100.0 * l.min_sphere_coverage, todo));
}

Gate OutlierGate(const GateInputs& in, const GateLimits& l) {
  const double v =
      in.samples > 0 ? static_cast<double>(in.outliers) / static_cast<double>(in.samples) : 0.0;
  if (v <= l.max_outlier_fraction) {
    return Make("outlier_fraction", true, v, l.max_outlier_fraction,
                Format("%zu of %zu fit samples (%.2f %%) were rejected as outliers, limit %.1f %%.",
                       in.outliers, in.samples, 100.0 * v, 100.0 * l.max_outlier_fraction));
  }
  return Make(
      "outlier_fraction", false, v, l.max_outlier_fraction,
      Format("%.1f %% of the fit samples are outliers (%zu of %zu, limit %.1f %%): look for "
             "electrical spikes, a loose connector, vibration, or magnetic objects moving "
             "near the turntable during the run, and repeat it.",
             100.0 * v, in.outliers, in.samples, 100.0 * l.max_outlier_fraction));
}

Gate GainGate(const GateInputs& in, const GateLimits& l) {
  const Eigen::Vector3d gain = in.model.matrix.rowwise().norm();
  double v = 0.0;
  Eigen::Index axis = 0;
  if (in.nominal_gain) {
    const Eigen::Vector3d dev = (gain.cwiseQuotient(*in.nominal_gain).array() - 1.0).abs();
    v = dev.maxCoeff(&axis);
  } else {
    Eigen::Index lo = 0;
    const double min = gain.minCoeff(&lo);
    v = min > 0.0 ? gain.maxCoeff() / min - 1.0 : 1e9;
    axis = lo;
  }
  const char* against = in.nominal_gain ? "its datasheet gain" : "the other axes";
  if (v <= l.max_gain_deviation) {
    return Make("gain_bounds", true, v, l.max_gain_deviation,
                Format("Every axis gain is within %.0f %% of %s (largest deviation %.1f %%).",
                       100.0 * l.max_gain_deviation, against, 100.0 * v));
  }
  return Make("gain_bounds", false, v, l.max_gain_deviation,
              Format("The %s axis gain deviates %.0f %% from %s (limit %.0f %%): check that "
                     "channel's supply and amplifier gain setting, a stuck or saturated output, "
                     "and that the declared output unit is right.",
                     kAxisNames[axis], 100.0 * v, against, 100.0 * l.max_gain_deviation));
}

Gate OffsetGate(const GateInputs& in, const GateLimits& l) {
  const Eigen::Vector3d gain = in.model.matrix.rowwise().norm();
  const Eigen::Vector3d zero = in.nominal_zero.value_or(Eigen::Vector3d::Zero());
  Eigen::Vector3d equiv;
  for (int i = 0; i < 3; ++i) {
    equiv(i) = gain(i) > 0.0 ? std::abs(in.model.offset(i) - zero(i)) / gain(i) : 1e12;
  }
  Eigen::Index axis = 0;
  const double v = equiv.maxCoeff(&axis);
  if (!in.nominal_zero) {
    // A voltage output's zero-field level is the sensor's own (2.5 V for a
    // 0-5 V part): without it an offset cannot be told from hard iron.
    return NotJudged("offset_bounds", v, l.max_offset_nT,
                     Format("No zero-field output was declared, so the offsets (largest %.0f nT "
                            "equivalent from 0) were reported, not judged; declare the sensor's "
                            "zero-field output to judge them against %.0f nT.",
                            v, l.max_offset_nT));
  }
  if (v <= l.max_offset_nT) {
    return Make("offset_bounds", true, v, l.max_offset_nT,
                Format("The largest offset is equivalent to %.0f nT, within the limit of %.0f nT.",
                       v, l.max_offset_nT));
  }
  return Make("offset_bounds", false, v, l.max_offset_nT,
              Format("The %s axis offset is equivalent to %.0f nT (limit %.0f nT): a magnetised "
                     "part on or near the sensor (hard iron), or a zero-field output far from the "
                     "declared one; the sensor may saturate. Demagnetise or move the part, and "
                     "check the declared zero-field output.",
                     kAxisNames[axis], v, l.max_offset_nT));
}

Gate FieldMagnitudeGate(const GateInputs& in, const GateLimits& l) {
  const Eigen::Vector3d gain = in.model.matrix.rowwise().norm();
  const double ratio = gain.cwiseQuotient(*in.nominal_gain).mean();
  const double measured = in.reference_total_nT * ratio;
  const double v = std::abs(measured - in.reference_total_nT);
  const char* ref =
      in.total_from_scalar ? "the scalar-magnetometer value" : "the field model's value";
  if (v <= l.max_field_magnitude_deviation_nT) {
    return Make("field_magnitude", true, v, l.max_field_magnitude_deviation_nT,
                Format("Judged from the fitted against the datasheet gains, the field at the "
                       "turntable is about %.0f nT, %.0f nT from %s (limit %.0f nT).",
                       measured, v, ref, l.max_field_magnitude_deviation_nT));
  }
  return Make("field_magnitude", false, v, l.max_field_magnitude_deviation_nT,
              Format("Judged from the fitted against the datasheet gains, the field at the "
                     "turntable is about %.0f nT against %.0f nT from %s (difference %.0f nT, "
                     "limit %.0f nT): magnetic interference near the turntable (steel, magnets, "
                     "current-carrying cables), a wrong reference, or gains far from the "
                     "datasheet. Survey the site with a scalar magnetometer and submit its "
                     "value as the reference total field.",
                     measured, in.reference_total_nT, ref, v, l.max_field_magnitude_deviation_nT));
}

Gate FieldDirectionGate(const GateInputs& in, const GateLimits& l) {
  const double v = *in.field_direction_deviation_deg;
  if (v <= l.max_field_direction_deviation_deg) {
    return Make("field_direction", true, v, l.max_field_direction_deviation_deg,
                Format("The field direction estimated from the data is %.2f° from the "
                       "reference, within the limit of %.2f°.",
                       v, l.max_field_direction_deviation_deg));
  }
  return Make("field_direction", false, v, l.max_field_direction_deviation_deg,
              Format("The field direction estimated from the data is %.2f° from the reference "
                     "(limit %.2f°): a magnetised object or steel near the turntable distorts "
                     "the field there, the reference (site and its hemisphere, date, turntable "
                     "yaw zero) is wrong, or the turntable angle columns are in the wrong "
                     "order. Remove the interference or measure the local field and submit it "
                     "as the reference.",
                     v, l.max_field_direction_deviation_deg));
}

}  // namespace

QualityReport EvaluateGates(const GateInputs& in, const GateLimits& limits) {
  QualityReport report;
  // The order is the order of the reasons: the first failed gate should name
  // the cause. A solver that did not converge and a matrix that is nearly
  // singular make every later figure meaningless; a misfit (residuals, field
  // direction) can mirror the matrix, so handedness is judged after them.
  if (in.solver) report.gates.push_back(ConvergedGate(in));
  report.gates.push_back(ConditioningGate(in, limits));
  report.gates.push_back(ClippingGate(in, limits));
  report.gates.push_back(ResidualGate(in, limits));
  if (in.field_direction_deviation_deg) report.gates.push_back(FieldDirectionGate(in, limits));
  report.gates.push_back(HandednessGate(in));
  if (in.pitch_zero_deg) report.gates.push_back(PitchZeroGate(in, limits));
  if (in.parameter_std_evaluated) report.gates.push_back(ParameterStdGate(in, limits));
  report.gates.push_back(CoverageGate(in, limits));
  report.gates.push_back(OutlierGate(in, limits));
  report.gates.push_back(GainGate(in, limits));
  report.gates.push_back(OffsetGate(in, limits));
  if (in.nominal_gain) report.gates.push_back(FieldMagnitudeGate(in, limits));
  if (in.validation_evaluated) {
    report.gates.push_back(ValidationGate(in, limits));
    report.gates.push_back(ValidationOutlierGate(in, limits));
  }
  for (const Gate& g : report.gates) {
    if (!g.passed) {
      report.passed = false;
      report.reasons.push_back(g.reason);
    }
  }
  return report;
}

}  // namespace magcal
