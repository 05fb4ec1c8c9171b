// Edge cases of FieldModel: poles, the date line, epoch boundaries, the first
// and last valid day, and every refused input with its sentence.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "magcal/common/error.h"
#include "magcal/geomag/field_model.h"
#include "test_support.h"

namespace magcal {
namespace {

using magcal::testing::SharedFieldModel;
using ::testing::HasSubstr;

constexpr GeomagModelId kIgrf14 = GeomagModelId::kIgrf14;
constexpr GeomagModelId kIgrf13 = GeomagModelId::kIgrf13;
constexpr GeomagModelId kWmm = GeomagModelId::kWmm2025;

double VectorDifference_nT(const SiteField& a, const SiteField& b) {
  return std::hypot(a.north_nT - b.north_nT, a.east_nT - b.east_nT, a.down_nT - b.down_nT);
}

double WrapDeg(double deg) { return std::remainder(deg, 360.0); }

TEST(FieldModelEdges, ValidityRangesAreThoseOfTheModels) {
  const FieldModel& m = SharedFieldModel();
  const GeomagValidity i14 = m.Validity(kIgrf14), i13 = m.Validity(kIgrf13), w = m.Validity(kWmm);
  EXPECT_EQ(i14.min_year, 1900.0);
  EXPECT_EQ(i14.max_year, 2030.0);
  EXPECT_EQ(i13.min_year, 1900.0);
  EXPECT_EQ(i13.max_year, 2025.0);
  EXPECT_EQ(w.min_year, 2025.0);
  EXPECT_EQ(w.max_year, 2030.0);
  EXPECT_EQ(i14.min_altitude_m, -1000.0);
  EXPECT_EQ(i14.max_altitude_m, 600000.0);
  EXPECT_EQ(w.max_altitude_m, 850000.0);
}

TEST(FieldModelEdges, AtThePolesOnlyTheDeclinationDependsOnTheGivenLongitude) {
  for (double lat : {90.0, -90.0}) {
    SCOPED_TRACE(lat);
    const SiteField ref = SharedFieldModel().Evaluate(kIgrf14, lat, 0.0, 0.0, 2020.0);
    ASSERT_TRUE(std::isfinite(ref.declination_deg));
    for (double lon : {45.0, 90.0, -135.0, 180.0}) {
      SCOPED_TRACE(lon);
      const SiteField f = SharedFieldModel().Evaluate(kIgrf14, lat, lon, 0.0, 2020.0);
      EXPECT_NEAR(f.horizontal_nT, ref.horizontal_nT, 1e-6);
      EXPECT_NEAR(f.total_nT, ref.total_nT, 1e-6);
      EXPECT_NEAR(f.down_nT, ref.down_nT, 1e-6);
      EXPECT_NEAR(f.inclination_deg, ref.inclination_deg, 1e-9);
      // North is the direction along the given meridian, so turning the
      // meridian by lon turns the declination by +lon at the north pole
      // (seen from above, east is clockwise there) and by -lon at the south.
      const double turn = lat > 0.0 ? lon : -lon;
      EXPECT_NEAR(WrapDeg(f.declination_deg - ref.declination_deg - turn), 0.0, 1e-6);
    }
  }
}

TEST(FieldModelEdges, ThePoleIsTheLimitApproachedAlongTheMeridian) {
  for (double lon : {0.0, 104.06, -60.0}) {
    SCOPED_TRACE(lon);
    const SiteField pole = SharedFieldModel().Evaluate(kWmm, 90.0, lon, 0.0, 2026.0);
    const SiteField near = SharedFieldModel().Evaluate(kWmm, 90.0 - 1e-7, lon, 0.0, 2026.0);
    EXPECT_LT(VectorDifference_nT(pole, near), 1e-2);
    EXPECT_NEAR(pole.declination_deg, near.declination_deg, 1e-4);
    const SiteField south = SharedFieldModel().Evaluate(kWmm, -90.0, lon, 0.0, 2026.0);
    const SiteField south_near = SharedFieldModel().Evaluate(kWmm, -90.0 + 1e-7, lon, 0.0, 2026.0);
    EXPECT_LT(VectorDifference_nT(south, south_near), 1e-2);
  }
}

TEST(FieldModelEdges, TheFieldIsContinuousAcrossTheDateLine) {
  for (GeomagModelId model : kAllGeomagModels) {
    const double year = model == kWmm ? 2026.0 : 2020.0;
    const SiteField west = SharedFieldModel().Evaluate(model, 30.0, 179.999999, 100.0, year);
    const SiteField at180 = SharedFieldModel().Evaluate(model, 30.0, 180.0, 100.0, year);
    const SiteField atm180 = SharedFieldModel().Evaluate(model, 30.0, -180.0, 100.0, year);
    const SiteField east = SharedFieldModel().Evaluate(model, 30.0, -179.999999, 100.0, year);
    EXPECT_LT(VectorDifference_nT(west, at180), 1e-3);
    EXPECT_LT(VectorDifference_nT(at180, east), 1e-3);
    EXPECT_LT(VectorDifference_nT(at180, atm180), 1e-6);
    EXPECT_EQ(at180.longitude_deg, 180.0);
    EXPECT_EQ(atm180.longitude_deg, 180.0);  // (-180, 180]
  }
}

TEST(FieldModelEdges, LongitudesUpTo360AreWrappedIntoMinus180To180) {
  const SiteField a = SharedFieldModel().Evaluate(kIgrf14, -20.0, 190.0, 0.0, 2020.0);
  const SiteField b = SharedFieldModel().Evaluate(kIgrf14, -20.0, -170.0, 0.0, 2020.0);
  EXPECT_EQ(a.longitude_deg, -170.0);
  EXPECT_LT(VectorDifference_nT(a, b), 1e-6);
  const SiteField c = SharedFieldModel().Evaluate(kIgrf14, -20.0, 360.0, 0.0, 2020.0);
  const SiteField d = SharedFieldModel().Evaluate(kIgrf14, -20.0, 0.0, 0.0, 2020.0);
  EXPECT_EQ(c.longitude_deg, 0.0);
  EXPECT_LT(VectorDifference_nT(c, d), 1e-6);
}

// IGRF is piecewise linear in time between 5-year epochs; degree 10 up to
// 1995 and 13 from 2000 (1995's missing terms interpolate from 0), and the SV
// extrapolation after the last epoch.
TEST(FieldModelEdges, TheFieldIsContinuousAcrossEpochBoundariesAndTheDegreeChange) {
  const double eps = 1e-6;  // years, ~30 s
  struct Boundary {
    GeomagModelId model;
    double year;
  };
  for (const Boundary b :
       {Boundary{kIgrf14, 1995.0}, Boundary{kIgrf14, 2000.0}, Boundary{kIgrf14, 2025.0},
        Boundary{kIgrf13, 1995.0}, Boundary{kIgrf13, 2000.0}, Boundary{kIgrf13, 2020.0}}) {
    SCOPED_TRACE(std::string(GeomagModelName(b.model)) + " " + std::to_string(b.year));
    for (double lat : {-60.0, 0.0, 30.67, 75.0}) {
      const SiteField before =
          SharedFieldModel().Evaluate(b.model, lat, 104.06, 500.0, b.year - eps);
      const SiteField at = SharedFieldModel().Evaluate(b.model, lat, 104.06, 500.0, b.year);
      const SiteField after =
          SharedFieldModel().Evaluate(b.model, lat, 104.06, 500.0, b.year + eps);
      // |SV| < 200 nT/yr, so 1e-6 yr moves the field < 2e-4 nT.
      EXPECT_LT(VectorDifference_nT(before, at), 1e-3);
      EXPECT_LT(VectorDifference_nT(at, after), 1e-3);
    }
  }
}

TEST(FieldModelEdges, TheSecularVariationIsTheSlopeBetweenEpochs) {
  // Within 2000-2005 the model is linear in time: the rate equals the chord.
  const SiteField a = SharedFieldModel().Evaluate(kIgrf14, 30.67, 104.06, 500.0, 2001.0);
  const SiteField b = SharedFieldModel().Evaluate(kIgrf14, 30.67, 104.06, 500.0, 2004.0);
  EXPECT_NEAR(a.secular_variation.north_nT_per_year, (b.north_nT - a.north_nT) / 3.0, 1e-6);
  EXPECT_NEAR(a.secular_variation.east_nT_per_year, (b.east_nT - a.east_nT) / 3.0, 1e-6);
  EXPECT_NEAR(a.secular_variation.down_nT_per_year, (b.down_nT - a.down_nT) / 3.0, 1e-6);
  // The derived rates are the derivatives of H, F, I, D (central difference).
  const double t = 2002.5, dt = 1e-3;
  const SiteField m = SharedFieldModel().Evaluate(kIgrf14, 30.67, 104.06, 500.0, t - dt);
  const SiteField c = SharedFieldModel().Evaluate(kIgrf14, 30.67, 104.06, 500.0, t);
  const SiteField p = SharedFieldModel().Evaluate(kIgrf14, 30.67, 104.06, 500.0, t + dt);
  const FieldRates& r = c.secular_variation;
  EXPECT_NEAR(r.horizontal_nT_per_year, (p.horizontal_nT - m.horizontal_nT) / (2 * dt), 1e-4);
  EXPECT_NEAR(r.total_nT_per_year, (p.total_nT - m.total_nT) / (2 * dt), 1e-4);
  EXPECT_NEAR(r.inclination_deg_per_year, (p.inclination_deg - m.inclination_deg) / (2 * dt), 1e-8);
  EXPECT_NEAR(r.declination_deg_per_year, (p.declination_deg - m.declination_deg) / (2 * dt), 1e-8);
}

// Every bound is inclusive: MaxTime 2030 means 2030-01-01T00:00:00Z is the
// last valid instant of IGRF-14 and WMM2025, one second later is refused.
TEST(FieldModelEdges, TheFirstAndLastValidInstantsAreAcceptedAndOneSecondBeyondIsNot) {
  struct Case {
    GeomagModelId model;
    const char* date;
    bool valid;
  };
  for (const Case c :
       {Case{kIgrf14, "1900-01-01", true}, Case{kIgrf14, "1899-12-31T23:59:59Z", false},
        Case{kIgrf14, "2029-12-31", true}, Case{kIgrf14, "2030-01-01", true},
        Case{kIgrf14, "2030-01-01T00:00:01Z", false}, Case{kIgrf14, "2030-01-02", false},
        Case{kIgrf13, "2025-01-01", true}, Case{kIgrf13, "2025-01-01T00:00:01Z", false},
        Case{kWmm, "2024-12-31T23:59:59Z", false}, Case{kWmm, "2025-01-01", true},
        Case{kWmm, "2030-01-01", true}, Case{kWmm, "2030-01-01T00:00:01Z", false}}) {
    SCOPED_TRACE(std::string(GeomagModelName(c.model)) + " " + c.date);
    FieldQuery q;
    q.model = c.model;
    q.latitude_deg = 30.67;
    q.longitude_deg = 104.06;
    q.altitude_m = 500.0;
    q.decimal_year = DecimalYearFromIsoDate(c.date);
    q.date_text = c.date;
    if (c.valid) {
      const SiteField f = SharedFieldModel().Evaluate(q);
      EXPECT_GT(f.total_nT, 40000.0);
      EXPECT_LT(f.total_nT, 60000.0);
    } else {
      EXPECT_THROW((void)SharedFieldModel().Evaluate(q), Error);
    }
  }
}

void ExpectRefused(const FieldQuery& q, const std::string& pointer, const std::string& sentence) {
  try {
    (void)SharedFieldModel().Evaluate(q);
    ADD_FAILURE() << "accepted " << sentence;
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
    EXPECT_EQ(e.pointer(), pointer);
    EXPECT_EQ(std::string(e.what()), sentence);
  }
}

FieldQuery Chengdu(GeomagModelId model = kIgrf14) {
  FieldQuery q;
  q.model = model;
  q.latitude_deg = 30.67;
  q.longitude_deg = 104.06;
  q.altitude_m = 500.0;
  q.decimal_year = model == kWmm ? 2026.0 : 2020.0;
  return q;
}

TEST(FieldModelEdges, RefusesDatesOutsideTheModelNamingDateAndRange) {
  FieldQuery q = Chengdu();
  q.date_text = "2031-05-01";
  q.decimal_year = DecimalYearFromIsoDate(q.date_text);
  ExpectRefused(q, "/date",
                "The date 2031-05-01 (decimal year 2031.32876712) is outside the validity of "
                "igrf14, 1900-01-01 to 2030-01-01 inclusive; the model is not extrapolated. Choose "
                "a date in that range or another model.");
  q = Chengdu(kIgrf13);
  q.decimal_year = 2026.0;
  ExpectRefused(q, "/date",
                "The date (decimal year 2026) is outside the validity of igrf13, 1900-01-01 to "
                "2025-01-01 inclusive; the model is not extrapolated. Choose a date in that range "
                "or another model.");
  q = Chengdu(kWmm);
  q.date_text = "2024-06-30";
  q.decimal_year = DecimalYearFromIsoDate(q.date_text);
  ExpectRefused(q, "/date",
                "The date 2024-06-30 (decimal year 2024.49453552) is outside the validity of "
                "wmm2025, 2025-01-01 to 2030-01-01 inclusive; the model is not extrapolated. "
                "Choose a date in that range or another model.");
}

TEST(FieldModelEdges, RefusesLatitudesBeyondThePoles) {
  const std::pair<double, const char*> cases[] = {
      {90.000001, "90.000001"}, {-90.5, "-90.5"}, {1e9, "1000000000"}};
  for (const auto& [lat, printed] : cases) {
    FieldQuery q = Chengdu();
    q.latitude_deg = lat;
    ExpectRefused(q, "/latitude_deg",
                  "latitude_deg " + std::string(printed) +
                      " is outside [-90, 90]; give the geodetic latitude in degrees, positive "
                      "north.");
  }
}

TEST(FieldModelEdges, RefusesLongitudesOutsideMinus180To360) {
  FieldQuery q = Chengdu();
  q.longitude_deg = -180.5;
  ExpectRefused(q, "/longitude_deg",
                "longitude_deg -180.5 is outside [-180, 360]; give the longitude in degrees, "
                "positive east.");
  q.longitude_deg = 360.25;
  ExpectRefused(q, "/longitude_deg",
                "longitude_deg 360.25 is outside [-180, 360]; give the longitude in degrees, "
                "positive east.");
}

TEST(FieldModelEdges, RefusesAltitudesOutsideTheModelsHeightRange) {
  FieldQuery q = Chengdu();
  q.altitude_m = -1000.5;
  ExpectRefused(q, "/altitude_m",
                "altitude_m -1000.5 is outside the range of igrf14 (-1000 m to 600000 m above the "
                "WGS84 ellipsoid).");
  q.altitude_m = 700000.0;
  ExpectRefused(q, "/altitude_m",
                "altitude_m 700000 is outside the range of igrf14 (-1000 m to 600000 m above the "
                "WGS84 ellipsoid).");
  // The same height is inside WMM2025's range (850 km); its bounds are inclusive.
  FieldQuery w = Chengdu(kWmm);
  w.altitude_m = 700000.0;
  EXPECT_NO_THROW((void)SharedFieldModel().Evaluate(w));
  w.altitude_m = 850000.0;
  EXPECT_NO_THROW((void)SharedFieldModel().Evaluate(w));
  w.altitude_m = -1000.0;
  EXPECT_NO_THROW((void)SharedFieldModel().Evaluate(w));
  w.altitude_m = 850001.0;
  ExpectRefused(w, "/altitude_m",
                "altitude_m 850001 is outside the range of wmm2025 (-1000 m to 850000 m above the "
                "WGS84 ellipsoid).");
}

TEST(FieldModelEdges, RefusesNonFiniteNumbersNamingTheParameter) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  FieldQuery q = Chengdu();
  q.latitude_deg = nan;
  ExpectRefused(q, "/latitude_deg", "latitude_deg is not a finite number (nan).");
  q = Chengdu();
  q.longitude_deg = -inf;
  ExpectRefused(q, "/longitude_deg", "longitude_deg is not a finite number (-inf).");
  q = Chengdu();
  q.altitude_m = inf;
  ExpectRefused(q, "/altitude_m", "altitude_m is not a finite number (inf).");
  q = Chengdu();
  q.decimal_year = nan;
  ExpectRefused(q, "/date", "date is not a finite decimal year.");
}

TEST(FieldModelEdges, LoadingFromADirectoryWithoutModelsSaysWhatToSet) {
  try {
    const FieldModel m(std::filesystem::path("/nonexistent/magcal-geomag"));
    ADD_FAILURE() << "loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable);
    EXPECT_THAT(e.what(), HasSubstr("cannot load the geomagnetic model igrf14 from "
                                    "/nonexistent/magcal-geomag/igrf14.wmm"));
    EXPECT_THAT(e.what(), HasSubstr("set MAGCAL_GEOMAG_DIR"));
  }
}

TEST(FieldModelEdges, TheDefaultDirectoryIsTheEnvironmentsWhenSet) {
  // ctest sets MAGCAL_GEOMAG_DIR to this build's generated models.
  const char* env = std::getenv("MAGCAL_GEOMAG_DIR");
  if (env != nullptr && *env != '\0') {
    EXPECT_EQ(DefaultGeomagDirectory(), std::filesystem::path(env));
  }
  EXPECT_TRUE(std::filesystem::exists(DefaultGeomagDirectory() / "igrf14.wmm.cof"));
  const FieldModel m = FieldModel::LoadDefault();
  EXPECT_EQ(m.directory(), DefaultGeomagDirectory());
}

}  // namespace
}  // namespace magcal
