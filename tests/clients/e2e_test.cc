// End to end: the real `magcal` tool and the client library against the real
// magcal-server (free loopback port, temporary database). Reduced protocols
// (few samples per turn, one turn) keep each run quick, also under ASan.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "magcal/client/client.h"
#include "magcal/testing/losing_proxy.h"
#include "magcal/testing/magcal_cli.h"
#include "magcal/testing/server_process.h"
#include "magcal/wire/resources.h"
#include "server_fixture.h"

namespace magcal::testing {
namespace {

// A small but complete protocol: 220 segments per repetition, both repetitions.
std::vector<std::string> SimulateArgs(const std::string& output) {
  return {"simulate", "--samples-per-turn", "12", "--turns", "1", "--seed", "7", "-o", output};
}

struct Stats {
  double rms = 0, max = 0;
  int n = 0;
  void Add(double e) {
    rms += e * e;
    max = std::max(max, std::abs(e));
    ++n;
  }
  [[nodiscard]] double Rms() const { return std::sqrt(rms / n); }
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  return cells;
}

class EndToEnd : public WithServer {};

TEST_F(EndToEnd, SimulateSubmitParamsApplyReproducesTheReportedErrors) {
  // simulate -> submit (JSON) -> params -> apply on the held-out statics.
  RunResult r = Magcal(SimulateArgs(dir_ / "run.json"), Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Magcal({"submit", "SN-E2E-1", dir_ / "run.json", "--json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const wire::CalibrationResource calibration = wire::ParseCalibrationResource(r.out);
  ASSERT_EQ(calibration.status, "accepted");
  ASSERT_TRUE(calibration.quality.roll_error_deg.has_value());

  // The human verdict of the same submission: the service replays its first answer.
  r = Magcal({"submit", "SN-E2E-1", dir_ / "run.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ACCEPTED: calibration " + calibration.id), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("field error |B|-F (nT):  before rms"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("pass "), std::string::npos) << r.out;
  // A voltage output without a declared zero-field level: its offsets are
  // reported, and the verdict must not show them as a pass.
  EXPECT_NE(r.out.find("n/a  offset_bounds"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(not judged)"), std::string::npos) << r.out;

  r = Magcal({"params", "SN-E2E-1", "-o", dir_ / "params.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("from the server, digest verified"), std::string::npos) << r.err;
  const wire::ParameterSet set = wire::ParseParameterSet(ReadFile(dir_ / "params.json"));
  EXPECT_EQ(set.calibration_id, calibration.id);
  EXPECT_EQ(set.matrix, calibration.parameters.matrix);

  // The same run as CSV; keep the rows the service evaluates on (validate statics).
  r = Magcal({"simulate", "--samples-per-turn", "12", "--turns", "1", "--seed", "7", "--format",
              "csv", "-o", dir_ / "run.csv"},
             Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::stringstream csv(ReadFile(dir_ / "run.csv"));
  std::string header;
  std::getline(csv, header);
  const auto columns = Split(header);
  const auto index = [&columns](const std::string& name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) -
                                    columns.begin());
  };
  std::string held_out = header + "\n";
  int kept = 0;
  for (std::string line; std::getline(csv, line);) {
    const auto cells = Split(line);
    if (cells[index("kind")] == "static" && cells[index("role")] == "validate") {
      held_out += line + "\n";
      ++kept;
    }
  }
  ASSERT_GT(kept, 100);
  WriteFile(dir_ / "held_out.csv", held_out);

  // The field the fit used: F of the request, the estimated direction when there is one.
  const double f = calibration.reference_field.total_nT;
  double incl = calibration.reference_field.inclination_deg;
  double decl = calibration.reference_field.declination_deg;
  if (calibration.parameters.estimated_field) {
    incl = calibration.parameters.estimated_field->inclination_deg;
    decl = calibration.parameters.estimated_field->declination_deg;
  }
  auto text = [](double v) {
    std::ostringstream o;
    o.precision(17);
    o << v;
    return o.str();
  };
  r = Magcal({"apply", "--params", dir_ / "params.json", "--field-fid",
              text(f) + "," + text(incl) + "," + text(decl), "--summary"},
             Env(), dir_ / "held_out.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("roll error: rms"), std::string::npos) << r.err;

  std::stringstream out(r.out);
  std::getline(out, header);
  const auto out_columns = Split(header);
  ASSERT_EQ(out_columns.back(), "roll_deg_measured");
  Stats field, roll;
  for (std::string line; std::getline(out, line);) {
    const auto cells = Split(line);
    const std::size_t n = cells.size();
    const double bx = std::stod(cells[n - 4]), by = std::stod(cells[n - 3]),
                 bz = std::stod(cells[n - 2]), roll_measured = std::stod(cells[n - 1]);
    field.Add(std::sqrt(bx * bx + by * by + bz * bz) - f);
    double e = std::remainder(roll_measured - std::stod(cells[index("roll_deg")]), 360.0);
    roll.Add(e);
  }
  ASSERT_EQ(field.n, kept);
  const auto& q = calibration.quality;
  EXPECT_NEAR(field.Rms(), q.field_error_nT.after.rms, 1e-6 * q.field_error_nT.after.rms + 1e-9);
  EXPECT_NEAR(field.max, q.field_error_nT.after.max, 1e-6 * q.field_error_nT.after.max + 1e-9);
  EXPECT_NEAR(roll.Rms(), q.roll_error_deg->after.rms, 1e-6 * q.roll_error_deg->after.rms + 1e-12);
  EXPECT_NEAR(roll.max, q.roll_error_deg->after.max, 1e-6 * q.roll_error_deg->after.max + 1e-12);
  // And these figures are the good ones (docs/spec/model.md §12.5 regime, 1 mV noise).
  EXPECT_LT(field.max, 200.0);
  EXPECT_LT(roll.max, 1.0);
}

// A chamber plateau from the CLI (docs/spec/model.md §18.5): the body carries temperature_C,
// and the stored calibration reports the temperatures and its parameter covariance.
TEST_F(EndToEnd, ASimulatedChamberPlateauCarriesItsTemperaturesToTheStoredCalibration) {
  RunResult r =
      Magcal({"simulate", "--samples-per-turn", "12", "--turns", "1", "--seed", "3", "--chamber-C",
              "-10", "--gain-tempco-ppm", "-3000", "-o", dir_ / "cold.json"},
             Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json body = nlohmann::json::parse(ReadFile(dir_ / "cold.json"));
  EXPECT_EQ(body["samples"]["columns"].back(), "temperature_C");
  r = Magcal({"submit", "SN-E2E-COLD", dir_ / "cold.json", "--json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const wire::CalibrationResource cal = wire::ParseCalibrationResource(r.out);
  ASSERT_TRUE(cal.temperature.has_value());
  EXPECT_NEAR(cal.temperature->mean_C, -10.0, 0.01);
  ASSERT_TRUE(cal.quality.parameter_covariance.has_value());
  ASSERT_TRUE(cal.quality.parameter_std.has_value());
  EXPECT_NEAR(std::sqrt((*cal.quality.parameter_covariance)(9, 9)),
              cal.quality.parameter_std->offset(0), 1e-9 * cal.quality.parameter_std->offset(0));
}

TEST_F(EndToEnd, ParamsRevalidatesWithEtagAndAnswersFromTheCacheWhenTheServerIsDown) {
  RunResult r = Magcal(SimulateArgs(dir_ / "run.json"), Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Magcal({"submit", "SN-E2E-2", dir_ / "run.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RunResult first = Magcal({"params", "SN-E2E-2"}, Env());
  ASSERT_EQ(first.exit_code, 0) << first.err;
  r = Magcal({"params", "SN-E2E-2"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("unchanged on the server (304)"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, first.out);

  r = Magcal({"params", "SN-E2E-2", "--format", "c-header"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("static const double MAGCAL_COMPENSATION_MATRIX[3][3]"), std::string::npos);

  server_->Terminate();
  r = Magcal({"params", "SN-E2E-2", "--attempts", "1"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, first.out);
  EXPECT_NE(r.err.find("OFFLINE"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("answered from the cache"), std::string::npos) << r.err;
  // Pinned version 1 was cached with the current one.
  r = Magcal({"params", "SN-E2E-2", "--version", "1", "--attempts", "1", "--quiet"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("answered from the cache"), std::string::npos) << r.err;
  // A sensor never fetched has no cached copy: unreachable.
  r = Magcal({"params", "SN-NEVER", "--attempts", "1"}, Env());
  EXPECT_EQ(r.exit_code, 4);
  ExpectOneErrorLine(r, "unreachable");
}

TEST_F(EndToEnd, ARetryAfterATimeoutReusesTheKeyAndMakesOneRecord) {
  RunResult r = Magcal(SimulateArgs(dir_ / "run.json"), Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  LosingProxy proxy(server_->port(), std::chrono::milliseconds(1500));

  client::ClientOptions options;
  options.server_url = "http://127.0.0.1:" + std::to_string(proxy.port());
  options.io_timeout = std::chrono::milliseconds(700);
  options.max_attempts = 3;
  options.retry_backoff = std::chrono::milliseconds(1200);  // the first answer is then stored
  const client::Client via_proxy(options);
  const client::SubmitResult result =
      via_proxy.Submit("SN-E2E-3", client::Submission::Json(ReadFile(dir_ / "run.json")));
  EXPECT_EQ(result.attempts, 2);
  EXPECT_EQ(proxy.posts(), 2);
  const auto keys = proxy.keys();
  ASSERT_EQ(keys.size(), 2U);
  EXPECT_FALSE(keys[0].empty());
  EXPECT_EQ(keys[0], keys[1]);
  EXPECT_EQ(keys[0], result.idempotency_key);

  client::ClientOptions direct_options;
  direct_options.server_url = server_->url();
  const client::Client direct(direct_options);
  const auto page = direct.Calibrations("SN-E2E-3");
  ASSERT_EQ(page.items.size(), 1U);
  EXPECT_EQ(page.items[0].id, result.calibration.id);
}

TEST_F(EndToEnd, ServerAnswersMapToTheDocumentedExitCodes) {
  // 404: a sensor without parameters.
  RunResult r = Magcal({"params", "SN-NONE"}, Env());
  EXPECT_EQ(r.exit_code, 6);
  ExpectOneErrorLine(r, "404");

  // 422 from the estimator: well-formed, but every sample at one attitude.
  nlohmann::json body = {
      {"site", {{"latitude_deg", 30.67}, {"longitude_deg", 104.06}, {"date", "2020-01-01"}}},
      {"segments", {{{"id", 0}, {"kind", "static"}, {"role", "fit"}}}},
      {"samples",
       {{"columns", {"segment", "yaw_deg", "pitch_deg", "roll_deg", "vx", "vy", "vz"}},
        {"rows", nlohmann::json::array()}}}};
  for (int i = 0; i < 20; ++i) body["samples"]["rows"].push_back({0, 0.0, 0.0, 0.0, 2.5, 2.4, 2.6});
  WriteFile(dir_ / "degenerate.json", body.dump());
  r = Magcal({"submit", "SN-BAD", dir_ / "degenerate.json"}, Env());
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "HTTP 422");

  // Rejected: a good run held to an impossible residual limit.
  r = Magcal(SimulateArgs(dir_ / "run.json"), Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json run = nlohmann::json::parse(ReadFile(dir_ / "run.json"));
  run["gates"] = {{"residual_rms", 1e-6}};
  WriteFile(dir_ / "strict.json", run.dump());
  r = Magcal({"submit", "SN-STRICT", dir_ / "strict.json"}, Env());
  EXPECT_EQ(r.exit_code, 3) << r.err << r.out;
  EXPECT_NE(r.out.find("REJECTED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL residual_rms"), std::string::npos) << r.out;
  r = Magcal({"params", "SN-STRICT"}, Env());
  EXPECT_EQ(r.exit_code, 6) << "a rejected calibration never becomes current";
}

TEST_F(EndToEnd, KeysAreRequiredOnceConfigured) {
  RunResult k =
      RunServerCommand({"keys", "create", "--role", "reader", "--db", server_->db_path().string()});
  ASSERT_EQ(k.exit_code, 0) << k.err;
  std::string reader_key = k.out;
  while (!reader_key.empty() && std::isspace(static_cast<unsigned char>(reader_key.back()))) {
    reader_key.pop_back();
  }
  if (const auto space = reader_key.find_last_of(" \n\t"); space != std::string::npos) {
    reader_key = reader_key.substr(space + 1);
  }
  RunResult r = Magcal(SimulateArgs(dir_ / "run.json"), Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Magcal({"submit", "SN-AUTH", dir_ / "run.json"}, Env());
  EXPECT_EQ(r.exit_code, 5) << r.err;
  ExpectOneErrorLine(r, "401");
  auto env = Env();
  env["MAGCAL_KEY"] = reader_key;
  r = Magcal({"submit", "SN-AUTH", dir_ / "run.json"}, env);
  EXPECT_EQ(r.exit_code, 5) << r.err;
  ExpectOneErrorLine(r, "403");
}

}  // namespace
}  // namespace magcal::testing
