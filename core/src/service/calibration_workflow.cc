#include "magcal/service/calibration_workflow.h"

#include <chrono>
#include <cmath>

#include "magcal/common/error.h"

namespace magcal::service {
namespace {

ResolvedReference Describe(const ReferenceField& field, std::string source, bool scalar) {
  ResolvedReference r;
  r.field = field;
  r.source = std::move(source);
  r.total_from_scalar = scalar;
  const Eigen::Vector3d ned = NseToNed<double>(field.nse_nT);
  r.north_nT = ned(0);
  r.east_nT = ned(1);
  r.down_nT = ned(2);
  r.total_nT = field.total_nT();
  r.inclination_deg = field.inclination_deg();
  r.declination_deg = field.declination_deg();
  return r;
}

}  // namespace

ResolvedReference ResolveReference(const FieldModel& field_model, const Site& site,
                                   const ReferenceSpec& reference, YawZero yaw_zero,
                                   const std::string& site_pointer,
                                   const std::string& reference_pointer) {
  const bool magnetic = yaw_zero == YawZero::kMagneticNorth;
  if (reference.total_nT) {
    const double f = *reference.total_nT;
    if (!std::isfinite(f) || f <= 0.0 || f > 1.0e6) {
      throw Error(ErrorKind::kUnprocessable,
                  "reference.total_nT must be a positive field intensity in nT (at most 1e6)",
                  reference_pointer + "/total_nT");
    }
  }
  if (!reference.model) {
    if (!reference.total_nT || !reference.inclination_deg || !reference.declination_deg) {
      throw Error(ErrorKind::kUnprocessable,
                  "a measured reference needs total_nT, inclination_deg and declination_deg",
                  reference_pointer);
    }
    const double inc = *reference.inclination_deg;
    const double dec = *reference.declination_deg;
    if (!std::isfinite(inc) || inc < -90.0 || inc > 90.0) {
      throw Error(ErrorKind::kUnprocessable, "reference.inclination_deg must be within [-90, 90]",
                  reference_pointer + "/inclination_deg");
    }
    if (!std::isfinite(dec) || dec < -180.0 || dec > 360.0) {
      throw Error(ErrorKind::kUnprocessable, "reference.declination_deg must be within [-180, 360]",
                  reference_pointer + "/declination_deg");
    }
    return Describe(ReferenceField::FromFid(*reference.total_nT, inc, magnetic ? 0.0 : dec),
                    "measured", true);
  }

  FieldQuery q;
  q.model = *reference.model;
  q.latitude_deg = site.latitude_deg;
  q.longitude_deg = site.longitude_deg;
  q.altitude_m = site.altitude_m;
  q.date_text = site.date;
  SiteField f;
  try {
    q.decimal_year = DecimalYearFromIsoDate(site.date);
    f = field_model.Evaluate(q);
  } catch (const Error& e) {
    throw Error(e.kind(), e.what(),
                e.pointer().empty() ? site_pointer : site_pointer + e.pointer());
  }
  const double total = reference.total_nT.value_or(f.total_nT);
  std::string source(GeomagModelName(q.model));
  if (reference.total_nT) source += "+total_nT";
  return Describe(
      ReferenceField::FromFid(total, f.inclination_deg, magnetic ? 0.0 : f.declination_deg),
      std::move(source), reference.total_nT.has_value());
}

CalibrationRun RunCalibration(const FieldModel& field_model, CalibrationJob job,
                              const std::string& site_pointer,
                              const std::string& reference_pointer) {
  CalibrationRun run;
  run.reference = ResolveReference(field_model, job.site, job.reference, job.yaw_zero, site_pointer,
                                   reference_pointer);
  CalibrationInput input;
  input.table = std::move(job.table);
  input.reference = run.reference.field;
  input.total_from_scalar = run.reference.total_from_scalar;
  input.method = job.method;
  input.limits = job.limits;
  input.nominal_zero = job.nominal_zero;
  input.angle_sigma_deg = job.angle_sigma_deg;
  input.right_handed_axes = job.right_handed_axes;
  const auto t0 = std::chrono::steady_clock::now();
  run.outcome = Calibrate(input);
  run.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.table = std::move(input.table);
  return run;
}

}  // namespace magcal::service
