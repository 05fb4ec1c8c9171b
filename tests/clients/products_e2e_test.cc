// Products end to end (docs/spec/api.md §11): the real `magcal` tool against the real server.
// `magcal params/apply/sync --product` work with a product serial as with a sensor's — digest
// verified, cached apart from the sensor's, offline from the cache — and apply the effective
// set; `magcal check` runs an acceptance check from a station.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calibration_bodies.h"
#include "magcal/common/number_format.h"
#include "magcal/testing/magcal_cli.h"
#include "magcal/testing/server_process.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/resources.h"
#include "server_fixture.h"

namespace magcal::testing {
namespace {

class ProductsEndToEnd : public WithServer {
 protected:
  void Post(const std::string& path, const std::string& body) const {
    auto res = server_->Client()->Post(path, body, "application/json");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 201) << res->body.substr(0, 400);
  }
};

/// The rms of |B| − F over the rows of `apply`'s output.
double FieldRms(const std::string& csv, double f_nT) {
  std::stringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> columns;
  for (std::stringstream h(line); std::getline(h, line, ',');) columns.push_back(line);
  const auto at = [&](const char* name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) -
                                    columns.begin());
  };
  double sum = 0.0;
  int n = 0;
  for (std::string row; std::getline(in, row) && n < 100000;) {
    std::vector<double> cells;
    for (std::stringstream r(row); std::getline(r, line, ',');)
      cells.push_back(std::atof(line.c_str()));
    const double b = std::hypot(cells[at("bx_nT")], cells[at("by_nT")], cells[at("bz_nT")]);
    sum += (b - f_nT) * (b - f_nT);
    ++n;
  }
  return n == 0 ? 1e9 : std::sqrt(sum / n);
}

TEST_F(ProductsEndToEnd, ParamsApplySyncAndCheckWorkWithAProductSerial) {
  Post("/v1/sensors/SN-PE/calibrations", CalibrationBody(ReducedRun(21)));
  Post("/v1/products/PR-E/installations?sensor_serial=SN-PE", PosesBody(Installed(), {}));

  RunResult r = Magcal({"params", "PR-E", "--product", "-o", dir_ / "pr.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("effective set of product PR-E version 1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("digest verified"), std::string::npos) << r.err;
  r = Magcal({"params", "SN-PE", "-o", dir_ / "sn.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(wire::ParseParameterSet(ReadFile(dir_ / "pr.json")).digest,
            wire::ParseParameterSet(ReadFile(dir_ / "sn.json")).digest);

  // apply: the product's effective set reads the site's F inside the host, the bare sensor's
  // set does not (the host's 800 nT show).
  sim::PoseRunOptions o;
  o.poses = 40;
  o.seed = 5;
  WriteFile(dir_ / "installed.csv", wire::RenderSamplesCsv(sim::SimulatePoses(Installed(), o)));
  const ReferenceField site = sim::ChengduIgrf2020();
  const double f = site.total_nT();
  const std::string fid = FormatShortest(f) + "," + FormatShortest(site.inclination_deg()) + "," +
                          FormatShortest(site.declination_deg());
  r = Magcal({"apply", "--params", dir_ / "pr.json", "--field-fid", fid}, Env(),
             dir_ / "installed.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(FieldRms(r.out, f), 60.0);  // the sensor noise: 1 mV is ~20 nT a sample
  r = Magcal({"apply", "--params", dir_ / "sn.json", "--field-fid", fid}, Env(),
             dir_ / "installed.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(FieldRms(r.out, f), 250.0);

  // check from a station: the product passes with its effective set, the bare sensor's set
  // in the host fails, naming the figure.
  o.poses = 12;
  o.samples_per_pose = 5;
  WriteFile(dir_ / "poses.json", PosesBody(Installed(), o));
  r = Magcal({"check", "PR-E", dir_ / "poses.json", "--product"}, Env());
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("PASSED: acceptance check"), std::string::npos) << r.out;
  r = Magcal({"check", "SN-PE", dir_ / "poses.json"}, Env());
  EXPECT_EQ(r.exit_code, 3) << r.err << r.out;
  EXPECT_NE(r.out.find("FAILED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("reason: "), std::string::npos) << r.out;
  r = Magcal({"check", "PR-NONE", dir_ / "poses.json", "--product"}, Env());
  EXPECT_EQ(r.exit_code, 6) << r.err;

  // The factory moves on: the product's set is unchanged and the tool says so.
  Post("/v1/sensors/SN-PE/calibrations", CalibrationBody(ReducedRun(22)));
  r = Magcal({"params", "PR-E", "--product"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("has moved on to version 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unchanged on the server (304)"), std::string::npos) << r.err;
  r = Magcal({"sync", "--product", "PR-E", dir_ / "line"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(wire::ParseParameterSet(ReadFile(dir_.path() / "line" / "PR-E.json")).digest,
            wire::ParseParameterSet(ReadFile(dir_ / "pr.json")).digest);
  EXPECT_NE(ReadFile(dir_.path() / "line" / "index.csv").find("PR-E"), std::string::npos);

  // Offline: both answered from their own cache entries.
  server_->Terminate();
  r = Magcal({"params", "PR-E", "--product", "--attempts", "1", "-o", dir_ / "pr2.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("OFFLINE"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("has moved on to version 2"), std::string::npos) << r.err;
  EXPECT_EQ(wire::ParseParameterSet(ReadFile(dir_ / "pr2.json")).digest,
            wire::ParseParameterSet(ReadFile(dir_ / "pr.json")).digest);
  r = Magcal({"params", "SN-PE", "--attempts", "1", "-o", dir_ / "sn2.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(wire::ParseParameterSet(ReadFile(dir_ / "sn2.json")).serial, "SN-PE");
}

}  // namespace
}  // namespace magcal::testing
