// Thermal parameter sets on the station (docs/spec/api.md §4.3, model.md §18): the client
// library's Compensator::Apply(v, temperature_C) evaluates M(T), c(T), refuses outside the
// calibrated range (or clamps with a warning when asked), and a set without a temperature
// block applies exactly as before; `magcal apply --temperature-column` does the same per
// row, and its output for a non-thermal set is the same bytes with or without the column.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "magcal/client/compensator.h"
#include "magcal/client/errors.h"
#include "magcal/common/number_format.h"
#include "magcal/testing/magcal_cli.h"
#include "magcal/testing/temp_dir.h"
#include "magcal/wire/resources.h"

namespace magcal::testing {
namespace {

using client::ClientError;
using client::Compensator;

const Eigen::Matrix3d kM = Eigen::Matrix3d::Identity() * 4e-5;
const Eigen::Vector3d kC = Eigen::Vector3d::Constant(2.5);

/// A first-order model about T₀ = 20 °C over [-10, 50]: each gain 100 ppm/°C, each offset
/// 1e-4 V/°C.
wire::ThermalBlock Block() {
  wire::ThermalBlock b;
  b.t0_C = 20.0;
  b.min_C = -10.0;
  b.max_C = 50.0;
  b.order = 1;
  for (int i = 0; i < 9; ++i) {
    const double m = kM(i / 3, i % 3);
    b.coefficients.push_back({m, m * 1e-4});
  }
  for (int i = 0; i < 3; ++i) b.coefficients.push_back({kC(i), 1e-4});
  b.std.assign(12, {1e-9, 1e-11});
  return b;
}

wire::ParameterSet ThermalSet() {
  return wire::MakeParameterSet("SN-T", 3, "t1", "2026-12-13T08:00:00Z", "V", kM, kC, Block());
}
wire::ParameterSet PlainSet() {
  return wire::MakeParameterSet("SN-T", 2, "c1", "2026-12-13T08:00:00Z", "V", kM, kC);
}

TEST(ClientThermal, AppliesTheModelAtTheTemperature) {
  const Compensator thermal(ThermalSet());
  ASSERT_TRUE(thermal.thermal());
  const Eigen::Vector3d v(2.9, 2.5, 2.1);
  for (const double t : {-10.0, 0.0, 20.0, 35.5, 50.0}) {
    const double dt = t - 20.0;
    const Compensator at(kM * (1.0 + 1e-4 * dt), kC + Eigen::Vector3d::Constant(1e-4 * dt));
    const Compensator::Applied a = thermal.Apply(v, t);
    EXPECT_FALSE(a.clamped);
    EXPECT_TRUE(a.field_nT.isApprox(at.FieldBody_nT(v), 1e-12)) << t;
  }
  // At T₀ it is the plain set's field.
  EXPECT_TRUE(
      thermal.Apply(v, 20.0).field_nT.isApprox(Compensator(PlainSet()).FieldBody_nT(v), 1e-14));
  // Without a temperature a thermal set is refused, saying what to give.
  try {
    (void)thermal.FieldBody_nT(v);
    ADD_FAILURE() << "applied a thermal set without a temperature";
  } catch (const ClientError& e) {
    EXPECT_NE(std::string(e.what()).find("--temperature-column"), std::string::npos) << e.what();
  }
}

TEST(ClientThermal, OutsideTheRangeItRefusesByDefaultAndClampsWithAWarningWhenAsked) {
  const Compensator thermal(ThermalSet());
  const Eigen::Vector3d v(2.9, 2.5, 2.1);
  try {
    (void)thermal.Apply(v, 60.0);
    ADD_FAILURE() << "extrapolated to 60 °C";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.kind(), client::FailureKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("60 °C"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[-10, 50] °C"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)thermal.Apply(v, -10.5), ClientError);
  EXPECT_THROW((void)thermal.Apply(v, std::nan(""), calib::OutsideRange::kClamp), ClientError);
  const Compensator::Applied hot = thermal.Apply(v, 60.0, calib::OutsideRange::kClamp);
  EXPECT_TRUE(hot.clamped);
  EXPECT_EQ(hot.evaluated_at_C, 50.0);
  EXPECT_NE(hot.warning.find("clamped"), std::string::npos) << hot.warning;
  EXPECT_EQ(hot.field_nT, thermal.Apply(v, 50.0).field_nT);
}

TEST(ClientThermal, ASetWithoutATemperatureBlockIgnoresTheTemperatureBitForBit) {
  const Compensator plain(PlainSet());
  EXPECT_FALSE(plain.thermal());
  const Eigen::Vector3d v(2.9, 2.5, 2.1);
  const Compensator::Applied a = plain.Apply(v, 99.0);
  EXPECT_FALSE(a.clamped);
  EXPECT_EQ(a.field_nT, plain.FieldBody_nT(v));
}

TEST(MagcalApplyThermal, ANonThermalSetGivesTheSameBytesWithOrWithoutATemperatureColumn) {
  const TempDir dir;
  WriteFile(dir / "p.json", wire::Dump(wire::ToJson(PlainSet())));
  WriteFile(dir / "in.csv", "id,vx,vy,vz,temp_C\n7,2.9,2.5,2.1,80\n8,2.4,2.6,2.5,-40\n");
  const RunResult without = Magcal({"apply", "--params", dir / "p.json"}, {}, dir / "in.csv");
  ASSERT_EQ(without.exit_code, 0) << without.err;
  const RunResult with = Magcal(
      {"apply", "--params", dir / "p.json", "--temperature-column", "temp_C"}, {}, dir / "in.csv");
  ASSERT_EQ(with.exit_code, 0) << with.err;
  EXPECT_EQ(with.out, without.out);
  EXPECT_NE(with.err.find("has no temperature block"), std::string::npos) << with.err;
  EXPECT_TRUE(without.out.starts_with("id,vx,vy,vz,temp_C,bx_nT,by_nT,bz_nT\n7,2.9,2.5,2.1,80,"))
      << without.out;
}

TEST(MagcalApplyThermal, AThermalSetIsAppliedPerRowAndRefusesOrClampsOutsideItsRange) {
  const TempDir dir;
  WriteFile(dir / "p.json", wire::Dump(wire::ToJson(ThermalSet())));
  WriteFile(dir / "in.csv", "vx,vy,vz,temp_C\n2.9,2.5,2.1,20\n2.9,2.5,2.1,35\n");
  RunResult r = Magcal({"apply", "--params", dir / "p.json"}, {}, dir / "in.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "--temperature-column");
  r = Magcal({"apply", "--params", dir / "p.json", "--temperature-column", "T"}, {},
             dir / "in.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "no column \"T\"");
  r = Magcal({"apply", "--params", dir / "p.json", "--temperature-column", "temp_C"}, {},
             dir / "in.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Compensator thermal(ThermalSet());
  const Eigen::Vector3d b = thermal.Apply(Eigen::Vector3d(2.9, 2.5, 2.1), 35.0).field_nT;
  EXPECT_NE(r.out.find("\n2.9,2.5,2.1,35," + FormatShortest(b(0)) + ","), std::string::npos)
      << r.out;
  WriteFile(dir / "hot.csv", "vx,vy,vz,temp_C\n2.9,2.5,2.1,20\n2.9,2.5,2.1,61\n");
  r = Magcal({"apply", "--params", dir / "p.json", "--temperature-column", "temp_C"}, {},
             dir / "hot.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "input line 3, column temp_C: the temperature 61 °C is outside");
  WriteFile(dir / "bad.csv", "vx,vy,vz,temp_C\n2.9,2.5,2.1,warm\n");
  r = Magcal({"apply", "--params", dir / "p.json", "--temperature-column", "temp_C"}, {},
             dir / "bad.csv");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "input line 2: temp_C \"warm\"");
  r = Magcal({"apply", "--params", dir / "p.json", "--temperature-column", "temp_C",
              "--clamp-temperature"},
             {}, dir / "hot.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: input line 3, column temp_C"), std::string::npos) << r.err;
  const Eigen::Vector3d edge = thermal.Apply(Eigen::Vector3d(2.9, 2.5, 2.1), 50.0).field_nT;
  EXPECT_NE(r.out.find("\n2.9,2.5,2.1,61," + FormatShortest(edge(0)) + ","), std::string::npos)
      << r.out;
}

}  // namespace
}  // namespace magcal::testing
