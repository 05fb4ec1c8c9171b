// The submission workflow of core/service on its own: the reference field it resolves from
// the site, the date and the reference spec (and the errors it reports, with their pointers),
// and what RunCalibration hands to Calibrate and reports back. Reduced simulated protocols
// (one turn of 24 samples per sweep) keep each fit well under a second.

#include "magcal/service/calibration_workflow.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"
#include "magcal/sim/simulator.h"

namespace magcal::service {
namespace {

// The job's site type (the one Site of magcal/model/site.h).
using Site = decltype(CalibrationJob::site);

const FieldModel& Models() {
  static const FieldModel model(DefaultGeomagDirectory());
  return model;
}

// Chengdu, the site of the paper and of the simulator's default field.
Site Chengdu(const std::string& date = "2020-01-01") { return {30.67, 104.06, 500.0, date}; }

ReferenceSpec Model(GeomagModelId id) {
  ReferenceSpec r;
  r.model = id;
  return r;
}

ReferenceSpec Measured(double total_nT, double inclination_deg, double declination_deg) {
  ReferenceSpec r;
  r.model = std::nullopt;
  r.total_nT = total_nT;
  r.inclination_deg = inclination_deg;
  r.declination_deg = declination_deg;
  return r;
}

SiteField Evaluate(GeomagModelId id, const Site& site) {
  FieldQuery q;
  q.model = id;
  q.latitude_deg = site.latitude_deg;
  q.longitude_deg = site.longitude_deg;
  q.altitude_m = site.altitude_m;
  q.decimal_year = DecimalYearFromIsoDate(site.date);
  q.date_text = site.date;
  return Models().Evaluate(q);
}

// The magcal::Error ResolveReference throws, with its kind and pointer.
Error ResolveError(const Site& site, const ReferenceSpec& reference,
                   const std::string& site_pointer = "/site",
                   const std::string& reference_pointer = "/reference") {
  try {
    ResolveReference(Models(), site, reference, YawZero::kGeographicNorth, site_pointer,
                     reference_pointer);
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "ResolveReference accepted the input";
  return Error(ErrorKind::kInternal, "no error");
}

// A small protocol on the default sensor in the IGRF-13 field of Chengdu, 2020.
CalibrationJob SmallJob(Method method) {
  sim::SimulationOptions o = sim::SimulationOptions::ScenarioA();
  o.samples_per_turn = 24;
  o.turns = 1;
  o.seed = 15;
  CalibrationJob job;
  job.table = sim::SimulateProtocol(sim::ErrorProfile{}, o).table;
  job.site = Chengdu();
  job.reference = Model(GeomagModelId::kIgrf13);
  job.method = method;
  return job;
}

TEST(ResolveReference, AModelIsEvaluatedAtTheSiteAndDate) {
  for (const char* date : {"2020-01-01", "2024-07-01"}) {
    SCOPED_TRACE(date);
    const SiteField f = Evaluate(GeomagModelId::kIgrf13, Chengdu(date));
    const ResolvedReference r = ResolveReference(
        Models(), Chengdu(date), Model(GeomagModelId::kIgrf13), YawZero::kGeographicNorth);
    EXPECT_EQ(r.source, "igrf13");
    EXPECT_FALSE(r.total_from_scalar);
    EXPECT_NEAR(r.north_nT, f.north_nT, 1e-6);
    EXPECT_NEAR(r.east_nT, f.east_nT, 1e-6);
    EXPECT_NEAR(r.down_nT, f.down_nT, 1e-6);
    EXPECT_NEAR(r.total_nT, f.total_nT, 1e-6);
    EXPECT_NEAR(r.inclination_deg, f.inclination_deg, 1e-9);
    EXPECT_NEAR(r.declination_deg, f.declination_deg, 1e-9);
    // The field handed to the fit is the same one.
    EXPECT_NEAR(r.field.total_nT(), f.total_nT, 1e-6);
    EXPECT_NEAR(r.field.declination_deg(), f.declination_deg, 1e-9);
  }
  // Four and a half years of secular variation move the field by tens of nT at least.
  const ResolvedReference a = ResolveReference(
      Models(), Chengdu("2020-01-01"), Model(GeomagModelId::kIgrf13), YawZero::kGeographicNorth);
  const ResolvedReference b = ResolveReference(
      Models(), Chengdu("2024-07-01"), Model(GeomagModelId::kIgrf13), YawZero::kGeographicNorth);
  EXPECT_GT(std::abs(a.total_nT - b.total_nT), 10.0);
}

TEST(ResolveReference, TheSimulatorsChengduFieldIsWhatIgrf13GivesThere) {
  const ResolvedReference r = ResolveReference(Models(), Chengdu(), Model(GeomagModelId::kIgrf13),
                                               YawZero::kGeographicNorth);
  const ReferenceField expected = sim::ChengduIgrf2020();
  EXPECT_NEAR(r.total_nT, expected.total_nT(), 5.0);
  EXPECT_NEAR(r.inclination_deg, expected.inclination_deg(), 0.01);
}

TEST(ResolveReference, WithMagneticNorthTheDeclinationIsZeroAndTheRestKept) {
  const SiteField f = Evaluate(GeomagModelId::kIgrf14, Chengdu());
  const ResolvedReference r =
      ResolveReference(Models(), Chengdu(), Model(GeomagModelId::kIgrf14), YawZero::kMagneticNorth);
  EXPECT_EQ(r.source, "igrf14");
  EXPECT_NEAR(r.declination_deg, 0.0, 1e-12);
  EXPECT_NEAR(r.east_nT, 0.0, 1e-9);
  EXPECT_NEAR(r.north_nT, f.horizontal_nT, 1e-6);
  EXPECT_NEAR(r.down_nT, f.down_nT, 1e-6);
  EXPECT_NEAR(r.inclination_deg, f.inclination_deg, 1e-9);
}

TEST(ResolveReference, AMeasuredTotalReplacesTheModelsIntensityAndKeepsItsDirection) {
  const SiteField f = Evaluate(GeomagModelId::kIgrf14, Chengdu());
  ReferenceSpec spec = Model(GeomagModelId::kIgrf14);
  spec.total_nT = 51000.0;
  const ResolvedReference r =
      ResolveReference(Models(), Chengdu(), spec, YawZero::kGeographicNorth);
  EXPECT_EQ(r.source, "igrf14+total_nT");
  EXPECT_TRUE(r.total_from_scalar);
  EXPECT_NEAR(r.total_nT, 51000.0, 1e-6);
  EXPECT_NEAR(r.inclination_deg, f.inclination_deg, 1e-9);
  EXPECT_NEAR(r.declination_deg, f.declination_deg, 1e-9);
}

TEST(ResolveReference, AFullyMeasuredFieldIsUsedWithoutEvaluatingAnyModel) {
  // The site's date is outside every model: it is not needed when nothing is evaluated.
  const Site far_future = Chengdu("2100-01-01");
  const ResolvedReference r = ResolveReference(Models(), far_future, Measured(50000.0, 48.0, -2.5),
                                               YawZero::kGeographicNorth);
  EXPECT_EQ(r.source, "measured");
  EXPECT_TRUE(r.total_from_scalar);
  EXPECT_NEAR(r.total_nT, 50000.0, 1e-6);
  EXPECT_NEAR(r.inclination_deg, 48.0, 1e-9);
  EXPECT_NEAR(r.declination_deg, -2.5, 1e-9);
  const double horizontal = 50000.0 * std::cos(DegToRad(48.0));
  EXPECT_NEAR(r.north_nT, horizontal * std::cos(DegToRad(-2.5)), 1e-6);
  EXPECT_NEAR(r.east_nT, horizontal * std::sin(DegToRad(-2.5)), 1e-6);
  EXPECT_NEAR(r.down_nT, 50000.0 * std::sin(DegToRad(48.0)), 1e-6);
  // Magnetic north: the measured declination is dropped too.
  const ResolvedReference m = ResolveReference(Models(), far_future, Measured(50000.0, 48.0, -2.5),
                                               YawZero::kMagneticNorth);
  EXPECT_NEAR(m.declination_deg, 0.0, 1e-12);
  EXPECT_NEAR(m.inclination_deg, 48.0, 1e-9);
}

TEST(ResolveReference, ADateOutsideTheModelsValidityIsUnprocessableAtTheSitesDate) {
  // IGRF-13 ends with 2025; IGRF-14 covers 2027.
  const Error e = ResolveError(Chengdu("2027-01-01"), Model(GeomagModelId::kIgrf13));
  EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
  EXPECT_EQ(e.pointer(), "/site/date");
  EXPECT_NE(std::string(e.what()).find("igrf13"), std::string::npos) << e.what();
  EXPECT_NO_THROW(ResolveReference(Models(), Chengdu("2027-01-01"), Model(GeomagModelId::kIgrf14),
                                   YawZero::kGeographicNorth));
}

TEST(ResolveReference, AMalformedDateIsAnInvalidArgumentAtTheSitesDate) {
  const Error e = ResolveError(Chengdu("2020-13-01"), Model(GeomagModelId::kIgrf14));
  EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
  EXPECT_EQ(e.pointer(), "/site/date");
}

TEST(ResolveReference, ABadSiteIsRefusedAtItsMemberUnderTheGivenSitePointer) {
  Site site = Chengdu();
  site.latitude_deg = 91.0;
  Error e = ResolveError(site, Model(GeomagModelId::kIgrf14));
  EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
  EXPECT_EQ(e.pointer(), "/site/latitude_deg");
  site = Chengdu();
  site.longitude_deg = std::numeric_limits<double>::quiet_NaN();
  e = ResolveError(site, Model(GeomagModelId::kIgrf14), "/runs/0/site");
  EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
  EXPECT_EQ(e.pointer(), "/runs/0/site/longitude_deg");
  site = Chengdu();
  site.altitude_m = 1.0e7;
  e = ResolveError(site, Model(GeomagModelId::kIgrf14));
  EXPECT_EQ(e.pointer(), "/site/altitude_m");
}

TEST(ResolveReference, AMeasuredReferenceNeedsAllThreeComponents) {
  ReferenceSpec spec = Measured(50000.0, 48.0, -2.5);
  spec.declination_deg.reset();
  const Error e = ResolveError(Chengdu(), spec, "/site", "/ref");
  EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
  EXPECT_EQ(e.pointer(), "/ref");
}

TEST(ResolveReference, MeasuredValuesOutOfRangeAreRefusedAtTheirPointers) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double total : {0.0, -1.0, nan, 2.0e6}) {
    SCOPED_TRACE(total);
    EXPECT_EQ(ResolveError(Chengdu(), Measured(total, 48.0, 0.0)).pointer(), "/reference/total_nT");
    ReferenceSpec with_model = Model(GeomagModelId::kIgrf14);
    with_model.total_nT = total;
    EXPECT_EQ(ResolveError(Chengdu(), with_model).pointer(), "/reference/total_nT");
  }
  for (double inclination : {-90.5, 90.5, nan}) {
    EXPECT_EQ(ResolveError(Chengdu(), Measured(50000.0, inclination, 0.0)).pointer(),
              "/reference/inclination_deg");
  }
  for (double declination : {-180.5, 360.5, nan}) {
    EXPECT_EQ(ResolveError(Chengdu(), Measured(50000.0, 48.0, declination)).pointer(),
              "/reference/declination_deg");
  }
}

TEST(RunCalibration, TheRequestedMethodIsTheOneRunAndAutoPicksRobustWithAttitudes) {
  for (Method method : {Method::kLinear, Method::kPaper, Method::kAuto}) {
    SCOPED_TRACE(std::string(ToString(method)));
    const CalibrationRun run = RunCalibration(Models(), SmallJob(method));
    EXPECT_EQ(run.outcome.method_used, method == Method::kAuto ? Method::kRobust : method);
  }
}

TEST(RunCalibration, TheFitUsesTheResolvedReference) {
  CalibrationJob job = SmallJob(Method::kLinear);
  job.yaw_zero = YawZero::kGeographicNorth;
  const ResolvedReference expected =
      ResolveReference(Models(), job.site, job.reference, YawZero::kGeographicNorth);
  const CalibrationRun run = RunCalibration(Models(), job);
  EXPECT_EQ(run.reference.source, "igrf13");
  EXPECT_NEAR(run.reference.total_nT, expected.total_nT, 1e-9);
  EXPECT_NEAR(run.reference.declination_deg, expected.declination_deg, 1e-12);
  EXPECT_NEAR(run.outcome.reference_used.total_nT(), expected.total_nT, 1e-6);
  // A declared field instead of the model: the fit takes its intensity.
  job = SmallJob(Method::kLinear);
  job.reference = Measured(49000.0, 48.1, 0.0);
  const CalibrationRun declared = RunCalibration(Models(), job);
  EXPECT_EQ(declared.reference.source, "measured");
  EXPECT_NEAR(declared.outcome.reference_used.total_nT(), 49000.0, 1e-6);
}

TEST(RunCalibration, ReferenceErrorsCarryTheCallersPointers) {
  CalibrationJob job = SmallJob(Method::kLinear);
  job.site.date = "2031-01-01";
  try {
    RunCalibration(Models(), job, "/batch/3/site", "/batch/3/reference");
    FAIL() << "a date outside IGRF-13 was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    EXPECT_EQ(e.pointer(), "/batch/3/site/date");
  }
  job = SmallJob(Method::kLinear);
  job.reference = Measured(-5.0, 48.0, 0.0);
  try {
    RunCalibration(Models(), job, "/batch/3/site", "/batch/3/reference");
    FAIL() << "a negative measured intensity was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.pointer(), "/batch/3/reference/total_nT");
  }
}

TEST(RunCalibration, TheSolveTimeIsMeasuredAroundTheFitOnly) {
  const auto t0 = std::chrono::steady_clock::now();
  const CalibrationRun run = RunCalibration(Models(), SmallJob(Method::kRobust));
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(run.solve_seconds, 0.0);
  EXPECT_LE(run.solve_seconds, wall_s);
}

TEST(RunCalibration, TheJobsOptionsArePassedOnToTheFit) {
  CalibrationJob job = SmallJob(Method::kRobust);
  job.angle_sigma_deg = 0.05;
  job.limits.max_residual_ratio = 2.75;
  job.nominal_zero = sim::ErrorProfile{}.zero_field_V;
  const CalibrationRun run = RunCalibration(Models(), job);
  EXPECT_TRUE(run.outcome.angle_sigma_declared);
  EXPECT_NEAR(run.outcome.angle_sigma_deg, 0.05, 1e-12);
  bool saw_residual = false, saw_offset = false;
  for (const Gate& g : run.outcome.quality.gates) {
    if (g.name == "residual_rms") {
      saw_residual = true;
      EXPECT_EQ(g.limit, 2.75);
    }
    if (g.name == "offset_bounds") {
      saw_offset = true;
      EXPECT_TRUE(g.judged) << "a declared zero-field output judges the offsets";
    }
  }
  EXPECT_TRUE(saw_residual);
  EXPECT_TRUE(saw_offset);

  // Without them: the angle σ is estimated, the offsets only reported.
  const CalibrationRun plain = RunCalibration(Models(), SmallJob(Method::kRobust));
  EXPECT_FALSE(plain.outcome.angle_sigma_declared);
  for (const Gate& g : plain.outcome.quality.gates) {
    if (g.name == "offset_bounds") {
      EXPECT_FALSE(g.judged);
    }
  }
}

TEST(RunCalibration, DeclaredLeftHandedAxesFailTheHandednessGateOfARightHandedSensor) {
  CalibrationJob job = SmallJob(Method::kLinear);
  job.right_handed_axes = false;
  const CalibrationRun run = RunCalibration(Models(), job);
  bool saw = false;
  for (const Gate& g : run.outcome.quality.gates) {
    if (g.name != "handedness") continue;
    saw = true;
    EXPECT_FALSE(g.passed) << g.reason;
  }
  EXPECT_TRUE(saw);
  EXPECT_FALSE(run.outcome.quality.passed);
}

}  // namespace
}  // namespace magcal::service
