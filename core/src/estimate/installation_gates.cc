#include "installation_gates.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "gate_sentences.h"
#include "magcal/estimate/coverage.h"

namespace magcal::installation {

namespace {

using detail::Fix;
using detail::Make;
using detail::NotJudged;
using detail::Sig;
using G = InstallationGate;

std::string_view Name(InstallationGate gate) { return ToString(gate); }

void Add(QualityReport& q, Gate gate) {
  if (!gate.passed) {
    q.passed = false;
    q.reasons.push_back(gate.reason);
  }
  q.gates.push_back(std::move(gate));
}

std::vector<Eigen::Vector3d> Directions(const GateContext& c, const Eigen::Vector3d& centre) {
  if (c.out.attitudes_known) return c.data.b_body_nT;
  std::vector<Eigen::Vector3d> d;
  d.reserve(c.data.u_nT.size());
  for (const auto& u : c.data.u_nT) d.push_back(u - centre);
  return d;
}

Gate CoverageGate(const GateContext& c, const Eigen::Vector3d& centre) {
  const auto directions = Directions(c, centre);
  const double value = SphereCoverage(directions);
  const double limit = c.in.limits.min_sphere_coverage;
  const std::string what = c.out.attitudes_known ? "the body-frame field directions of the poses"
                                                 : "the field directions the sensor saw";
  if (value >= limit) {
    return Make(Name(G::kCoverage), true, value, limit,
                Fix(100.0 * value, 0) + " % of the sphere is covered by " + what + ".");
  }
  return Make(Name(G::kCoverage), false, value, limit,
              "Only " + Fix(100.0 * value, 0) + " % of the sphere is covered by " + what +
                  " (at least " + Fix(100.0 * limit, 0) +
                  " % needed): the samples cannot tell the host's soft and hard iron apart. "
                  "Turn the product through more orientations (both ways up, every heading).");
}

Gate ConditioningGate(const GateContext& c, const FitResult* fit) {
  const double value = fit ? fit->conditioning : 0.0;
  const double limit = c.in.limits.min_conditioning;
  if (fit && value >= limit) {
    return Make(Name(G::kConditioning), true, value, limit,
                "The least-determined combination of S and h is determined " +
                    Fix(std::sqrt(value) * 100.0, 1) +
                    " % as well as the best (scaled information, λmin/λmax " + Sig(value, 3) +
                    ").");
  }
  return Make(Name(G::kConditioning), false, value, limit,
              std::string(fit ? "The samples determine some combination of S and h poorly "
                                "(scaled information λmin/λmax " +
                                    Sig(value, 3) + ", limit " + Sig(limit, 3) + ")"
                              : "The samples fix no host: too few of them, or their field "
                                "directions do not span three dimensions") +
                  ". Record more orientations spread over the sphere.");
}

Gate ResidualGate(const GateContext& c, const FitResult& fit) {
  const double limit = c.in.limits.max_residual_ratio;
  const std::string unit = c.out.attitudes_known ? " output units per axis-sample" : " nT in |B|";
  if (!fit.residual_ratio) {
    return NotJudged(Name(G::kResidualRms), fit.residual_rms, limit,
                     "The residual rms is " + Sig(fit.residual_rms, 3) + unit +
                         "; the factory set carries no noise estimate to judge it by.");
  }
  const double value = *fit.residual_ratio;
  const bool ok = value <= limit;
  return Make(Name(G::kResidualRms), ok, value, limit,
              "The residuals are " + Fix(value, 2) + " times the sensor noise of the factory set" +
                  (ok ? "."
                      : " (limit " + Fix(limit, 2) +
                            "): the host is not a fixed soft and hard iron. Look for "
                            "currents that change during the run (motors, heaters), "
                            "loose steel, or poses recorded wrongly."));
}

Gate ParameterStdGate(const GateContext& c, const InstallationEstimate& e) {
  const double s_std = e.soft_iron_std.maxCoeff();
  const double h_std = e.hard_iron_std_nT.maxCoeff() / c.out.field_nT;
  const double value = std::max(s_std, h_std);
  const double limit = c.in.limits.max_relative_parameter_std;
  const bool ok = value <= limit;
  return Make(Name(G::kParameterStd), ok, value, limit,
              "The largest std of an S entry is " + Sig(s_std, 3) + " and of h " +
                  Sig(e.hard_iron_std_nT.maxCoeff(), 3) + " nT (" + Sig(h_std, 3) + " of F)" +
                  (ok ? "." : "; limit " + Sig(limit, 3) + ": record more samples."));
}

Gate FieldMagnitudeGate(const GateContext& c, const InstallationEstimate& e) {
  std::vector<double> norms;
  norms.reserve(c.data.u_nT.size());
  for (const auto& u : c.data.u_nT) norms.push_back((u - e.hard_iron_nT).norm());
  const auto mid = norms.begin() + static_cast<std::ptrdiff_t>(norms.size() / 2);
  std::nth_element(norms.begin(), mid, norms.end());
  const double value = std::abs(*mid - c.out.field_nT);
  const double limit = c.in.limits.max_field_magnitude_deviation_nT;
  const bool ok = value <= limit;
  return Make(Name(G::kFieldMagnitude), ok, value, limit,
              "With the host's hard iron removed, the factory set reads a median |B| " +
                  Fix(*mid, 0) + " nT against the site's F " + Fix(c.out.field_nT, 0) + " nT" +
                  (ok ? "."
                      : " (limit " + Fix(limit, 0) +
                            " nT): the site field is wrong, the site is disturbed, or "
                            "the sensor is not the one the factory set belongs to."));
}

// The hard iron |h| and the soft-iron field ‖P − I‖₂·F (P = (S Sᵀ)^½, S's stretch: a turn of
// the sensor in its mount adds no field) are judged each on its own against the limit
// (docs/spec/model.md §17.5): they have different causes and remedies, and a sum would fail an
// acceptable hard iron at a site of larger F.
Gate EffectGate(const GateContext& c, const InstallationEstimate& e) {
  const Eigen::Matrix3d soft =
      c.out.field_nT * (LeftPolarFactor(e.soft_iron) - Eigen::Matrix3d::Identity());
  const double soft_nT = Eigen::JacobiSVD<Eigen::Matrix3d>(soft).singularValues()(0);
  const double hard_nT = e.hard_iron_nT.norm();
  const double value = std::max(soft_nT, hard_nT);
  const double limit = c.in.limits.max_installation_effect_nT;
  const bool ok = value <= limit;
  std::string over;
  if (hard_nT > limit) over = "its hard iron";
  if (soft_nT > limit) over += std::string(over.empty() ? "" : " and ") + "its soft iron";
  return Make(Name(G::kInstallationEffect), ok, value, limit,
              "The host adds a hard iron of " + Fix(hard_nT, 0) +
                  " nT and a soft-iron field of up to " + Fix(soft_nT, 0) + " nT at this site's F" +
                  (ok ? "."
                      : "; " + over + " is over the limit of " + Fix(limit, 0) +
                            " nT: move the sensor away from the steel or currents that "
                            "cause it, or raise the limit if the design accepts it."));
}

Gate RotationGate(const GateContext& c, const InstallationEstimate& e) {
  if (!c.out.attitudes_known) {
    return NotJudged(Name(G::kRotation), 0.0, 0.0,
                     "Not observable without attitudes: a rotation of the sensor by the host "
                     "cannot be seen in attitude-free data, so none is in the effective set (the "
                     "factory misalignment is kept). An installation with known attitudes, or "
                     "the acceptance check, shows one.");
  }
  const double deg = e.rotation_deg.value_or(0.0);
  return NotJudged(Name(G::kRotation), deg, 0.0,
                   "The host turns the sensor by " + Fix(deg, 3) +
                       "° (the rotation of S = R·P), seen through the known attitudes and kept "
                       "in the effective set.");
}

}  // namespace

QualityReport Judge(const GateContext& c, const FitResult* fit) {
  QualityReport q;
  const InstallationEstimate* e = c.out.estimate ? &*c.out.estimate : nullptr;
  if (e != nullptr) {
    Add(q, FieldMagnitudeGate(c, *e));
  }
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  if (e != nullptr) {
    centre = e->hard_iron_nT;
  } else {
    for (const auto& u : c.data.u_nT) centre += u / static_cast<double>(c.data.u_nT.size());
  }
  Add(q, CoverageGate(c, centre));
  Add(q, ConditioningGate(c, fit));
  if (fit == nullptr || e == nullptr) return q;
  if (!c.out.attitudes_known) {
    Add(q, Make(Name(G::kConverged), fit->converged, fit->converged ? 1.0 : 0.0, 1.0,
                fit->converged ? "The Gauss–Newton fit converged in " +
                                     std::to_string(fit->iterations) + " steps."
                               : "The Gauss–Newton fit did not converge in " +
                                     std::to_string(fit->iterations) +
                                     " steps: the samples do not lie on one ellipsoid."));
  }
  Add(q, ResidualGate(c, *fit));
  Add(q, ParameterStdGate(c, *e));
  Add(q, EffectGate(c, *e));
  Add(q, RotationGate(c, *e));
  return q;
}

QualityReport JudgeWithoutField(const GateContext& c) {
  QualityReport q;
  Add(q, Make(Name(G::kFieldMagnitude), false, 0.0, c.in.limits.max_field_magnitude_deviation_nT,
              "An attitude-free installation needs the field magnitude |B| at the site: give "
              "the site (its field model's F) or a surveyed total_nT. Nothing was fitted."));
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& u : c.data.u_nT) centre += u / static_cast<double>(c.data.u_nT.size());
  Add(q, CoverageGate(c, centre));
  return q;
}

}  // namespace magcal::installation
