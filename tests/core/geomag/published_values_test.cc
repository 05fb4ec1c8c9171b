// Golden tests against published values: NOAA's WMM2025 report table, BGS's
// IGRF-14 points (geocentric), the Chengdu site of docs/spec/model.md §8 (IGRF-13) and
// the sample answer of docs/spec/api.md (IGRF-14).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/MagneticModel.hpp>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"
#include "magcal/geomag/field_model.h"
#include "test_support.h"

namespace magcal {
namespace {

using magcal::testing::GeneratedModelDir;
using magcal::testing::ReadBytes;
using magcal::testing::SharedFieldModel;
using magcal::testing::SourceDataDir;

// The report prints 0.1 nT, 0.01 deg, 0.1 nT/yr and 0.01 deg/yr.
constexpr double kField_nT = 0.1;
constexpr double kAngle_deg = 0.01;
constexpr double kRate_nT = 0.1;
constexpr double kRate_deg = 0.01;

std::vector<std::vector<double>> ReadTable(const std::string& file, char separator) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(ReadBytes(SourceDataDir() / "testvalues" / file));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.starts_with("date")) continue;
    if (separator != ' ') {
      for (char& c : line) c = c == separator ? ' ' : c;
    }
    std::istringstream fields(line);
    std::vector<double> row;
    std::string f;
    while (fields >> f) row.push_back(f == "NaN" ? std::nan("") : std::stod(f));
    rows.push_back(row);
  }
  return rows;
}

TEST(PublishedValues, ReproducesEveryRowOfTheWmm2025ReportTable) {
  const auto rows = ReadTable("WMM2025_TEST_VALUE_TABLE_FOR_REPORT.txt", ' ');
  ASSERT_EQ(rows.size(), 12U);
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 19U);
    SCOPED_TRACE("WMM2025 " + std::to_string(r[0]) + " h=" + std::to_string(r[1]) +
                 " km lat=" + std::to_string(r[2]) + " lon=" + std::to_string(r[3]));
    const SiteField f =
        SharedFieldModel().Evaluate(GeomagModelId::kWmm2025, r[2], r[3], r[1] * 1000.0, r[0]);
    EXPECT_NEAR(f.north_nT, r[4], kField_nT);
    EXPECT_NEAR(f.east_nT, r[5], kField_nT);
    EXPECT_NEAR(f.down_nT, r[6], kField_nT);
    EXPECT_NEAR(f.horizontal_nT, r[7], kField_nT);
    EXPECT_NEAR(f.total_nT, r[8], kField_nT);
    EXPECT_NEAR(f.inclination_deg, r[9], kAngle_deg);
    EXPECT_NEAR(f.declination_deg, r[10], kAngle_deg);
    const FieldRates& sv = f.secular_variation;
    EXPECT_NEAR(sv.north_nT_per_year, r[12], kRate_nT);
    EXPECT_NEAR(sv.east_nT_per_year, r[13], kRate_nT);
    EXPECT_NEAR(sv.down_nT_per_year, r[14], kRate_nT);
    EXPECT_NEAR(sv.horizontal_nT_per_year, r[15], kRate_nT);
    EXPECT_NEAR(sv.total_nT_per_year, r[16], kRate_nT);
    EXPECT_NEAR(sv.inclination_deg_per_year, r[17], kRate_deg);
    EXPECT_NEAR(sv.declination_deg_per_year, r[18], kRate_deg);
  }
}

// The BGS points are geocentric (radius, geocentric colatitude) with the field
// in the geocentric frame (X = -B_theta, Z = -B_r). Convert the point to
// geodetic, evaluate, and rotate the geodetic NED field about east by
// delta = geodetic - geocentric latitude: X_c = X cos d - Z sin d,
// Z_c = Z cos d + X sin d.
struct GeocentricField {
  double x_nT, y_nT, z_nT;
};

GeocentricField RotateToGeocentric(double north_nT, double east_nT, double down_nT,
                                   double geodetic_lat_deg, double geocentric_lat_deg) {
  const double d = DegToRad(geodetic_lat_deg - geocentric_lat_deg);
  return {north_nT * std::cos(d) - down_nT * std::sin(d), east_nT,
          down_nT * std::cos(d) + north_nT * std::sin(d)};
}

TEST(PublishedValues, ReproducesEveryBgsIgrf14GeocentricPoint) {
  const auto rows = ReadTable("IGRF14_BGS_pyIGRF_geocentric_test_values.csv", ',');
  ASSERT_EQ(rows.size(), 12U);
  const GeographicLib::Geocentric& wgs84 = GeographicLib::Geocentric::WGS84();
  // For the points FieldModel refuses (deeper than the model's MinHeight,
  // -1000 m), the same generated igrf14 files are evaluated directly.
  const GeographicLib::MagneticModel raw("igrf14", GeneratedModelDir().string());
  const GeomagValidity validity = SharedFieldModel().Validity(GeomagModelId::kIgrf14);
  int refused = 0;
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 7U);
    const double year = r[0], colat = r[1], lon = r[2], radius_m = r[3] * 1000.0;
    SCOPED_TRACE("IGRF-14 " + std::to_string(year) + " colat=" + std::to_string(colat) +
                 " lon=" + std::to_string(lon) + " r=" + std::to_string(r[3]) + " km");
    const double psi = 90.0 - colat;
    const double x = radius_m * std::cos(DegToRad(psi)) * std::cos(DegToRad(lon));
    const double y = radius_m * std::cos(DegToRad(psi)) * std::sin(DegToRad(lon));
    const double z = radius_m * std::sin(DegToRad(psi));
    double lat = 0.0, lon_gd = 0.0, h = 0.0;
    wgs84.Reverse(x, y, z, lat, lon_gd, h);
    double north = 0.0, east = 0.0, down = 0.0;
    if (h >= validity.min_altitude_m) {
      const SiteField f = SharedFieldModel().Evaluate(GeomagModelId::kIgrf14, lat, lon_gd, h, year);
      north = f.north_nT;
      east = f.east_nT;
      down = f.down_nT;
    } else {
      ++refused;
      EXPECT_THROW((void)SharedFieldModel().Evaluate(GeomagModelId::kIgrf14, lat, lon_gd, h, year),
                   Error);
      double be = 0.0, bn = 0.0, bu = 0.0;
      raw(year, lat, lon_gd, h, be, bn, bu);
      north = bn;
      east = be;
      down = -bu;
    }
    const GeocentricField g = RotateToGeocentric(north, east, down, lat, psi);
    EXPECT_NEAR(g.x_nT, r[4], kField_nT);
    EXPECT_NEAR(g.y_nT, r[5], kField_nT);
    EXPECT_NEAR(g.z_nT, r[6], kField_nT);
  }
  // 6300 km at colatitude 175 and 6350 km at 155 lie 10-60 km below the ellipsoid.
  EXPECT_EQ(refused, 2);
}

struct PrintedSite {
  GeomagModelId model;
  double year;
  double x, y, z, h, f, d, i;
};

void ExpectChengdu(const PrintedSite& p, double angle_tol_deg) {
  // docs/spec/model.md §8 / docs/spec/api.md: Chengdu, 30.67 N 104.06 E, 500 m above WGS84.
  const SiteField f = SharedFieldModel().Evaluate(p.model, 30.67, 104.06, 500.0, p.year);
  EXPECT_NEAR(f.north_nT, p.x, kField_nT);
  EXPECT_NEAR(f.east_nT, p.y, kField_nT);
  EXPECT_NEAR(f.down_nT, p.z, kField_nT);
  EXPECT_NEAR(f.horizontal_nT, p.h, kField_nT);
  EXPECT_NEAR(f.total_nT, p.f, kField_nT);
  EXPECT_NEAR(f.declination_deg, p.d, angle_tol_deg);
  EXPECT_NEAR(f.inclination_deg, p.i, angle_tol_deg);
}

TEST(PublishedValues, ReproducesTheChengduSiteOfModelMdWithIgrf13) {
  // Printed to 0.1 nT and 0.001 deg.
  ExpectChengdu(
      {GeomagModelId::kIgrf13, 2020.0, 33972.7, -1350.5, 37939.1, 33999.6, 50944.5, -2.276, 48.135},
      0.001);
  ExpectChengdu(
      {GeomagModelId::kIgrf13, 2021.0, 33959.6, -1398.4, 38039.5, 33988.4, 51011.9, -2.358, 48.219},
      0.001);
}

TEST(PublishedValues, ReproducesTheSampleAnswerOfApiMdWithIgrf14) {
  ExpectChengdu({GeomagModelId::kIgrf14, DecimalYearFromIsoDate("2020-01-01"), 33968.3, -1348.9,
                 37938.9, 33995.1, 50941.4, -2.274, 48.138},
                0.001);
}

TEST(PublishedValues, ModelMdSecularVariationAtChengduHasThePrintedSize) {
  // docs/spec/model.md §8: dF/dt ~ +67 nT/yr and dI/dt ~ +0.085 deg/yr (2020-2021).
  const SiteField f =
      SharedFieldModel().Evaluate(GeomagModelId::kIgrf13, 30.67, 104.06, 500.0, 2020.5);
  EXPECT_NEAR(f.secular_variation.total_nT_per_year, 67.0, 1.0);
  EXPECT_NEAR(f.secular_variation.inclination_deg_per_year, 0.085, 0.002);
}

}  // namespace
}  // namespace magcal
