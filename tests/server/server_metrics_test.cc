// GET /metrics of the real binary, read the way Prometheus reads it: after a known set of
// requests, the body is parsed by Prometheus' own text parser (parse_metrics.py, Debian's
// python3-prometheus-client) and every metric docs/operations.md and
// deploy/prometheus/alerts.yaml rely on must be there, with its type, labels and count.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "calibration_bodies.h"
#include "magcal/testing/build_paths.h"
#include "magcal/testing/server_process.h"

namespace magcal::testing {
namespace {

using nlohmann::json;

std::string ReadWhole(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The exposition parsed by prometheus_client (parse_metrics.py); fails the test if it does not
/// parse.
json ParseExposition(const ServerProcess& server, const std::string& body) {
  const std::filesystem::path in = server.directory() / "metrics.txt";
  const std::filesystem::path err = server.directory() / "parse_metrics.err";
  std::ofstream(in) << body;
  const std::string command = std::string("'") + build_paths::kPython3 + "' '" +
                              build_paths::kSourceDir + "/tests/server/parse_metrics.py' < '" +
                              in.string() + "' 2> '" + err.string() + "'";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) {
    ADD_FAILURE() << "cannot run " << command;
    return json::object();
  }
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = ::pclose(pipe);
  const bool parsed = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  EXPECT_TRUE(parsed) << ReadWhole(err) << "\n--- the exposition:\n" << body;
  return parsed ? json::parse(out) : json::object();
}

/// The value of the one sample `name` of `family` whose labels include `labels`; -1 if none.
double Sample(const json& families, const std::string& family, const std::string& name,
              const json& labels) {
  if (!families.contains(family)) return -1.0;
  for (const json& s : families[family]["samples"]) {
    if (s["name"] != name) continue;
    bool match = true;
    for (const auto& [k, v] : labels.items()) match = match && s["labels"].value(k, "") == v;
    if (match) return s["value"].get<double>();
  }
  return -1.0;
}

TEST(MetricsScrape, ParsesAsPrometheusTextAndCountsTheRequestsMade) {
  ServerProcess server;
  auto client = server.Client();
  for (int i = 0; i < 3; ++i) {
    auto res = client->Get("/livez");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200);
  }
  auto missing = client->Get("/no/such/route");
  ASSERT_TRUE(missing);
  ASSERT_EQ(missing->status, 404);
  auto accepted = client->Post("/v1/sensors/SN-MET-1/calibrations", CalibrationBody(ReducedRun(31)),
                               "application/json");
  ASSERT_TRUE(accepted);
  ASSERT_EQ(accepted->status, 201) << accepted->body;
  ASSERT_EQ(json::parse(accepted->body)["status"], "accepted");
  json rejected_body = json::parse(CalibrationBody(ReducedRun(32)));
  rejected_body["gates"] = {{"coverage", 0.999}};  // more than a reduced run covers
  auto rejected =
      client->Post("/v1/sensors/SN-MET-2/calibrations", rejected_body.dump(), "application/json");
  ASSERT_TRUE(rejected);
  ASSERT_EQ(rejected->status, 201) << rejected->body;
  ASSERT_EQ(json::parse(rejected->body)["status"], "rejected");

  // One keep-alive connection is served by one server thread in order, so each request above
  // was counted (the access-log hook runs after its answer is written) before this one starts.
  auto scrape = client->Get("/metrics");
  ASSERT_TRUE(scrape);
  ASSERT_EQ(scrape->status, 200);
  EXPECT_EQ(scrape->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  const json m = ParseExposition(server, scrape->body);

  // Each family with its type (prometheus_client names a counter's family without _total).
  const json types = {{"magcal_http_requests", "counter"},
                      {"magcal_http_request_duration_seconds", "histogram"},
                      {"magcal_calibrations", "counter"},
                      {"magcal_solve_duration_seconds", "histogram"},
                      {"magcal_database_duration_seconds", "histogram"}};
  for (const auto& [family, type] : types.items()) {
    ASSERT_TRUE(m.contains(family)) << family << " is missing from\n" << scrape->body;
    EXPECT_EQ(m[family]["type"], type) << family;
  }

  const json livez = {{"route", "/livez"}, {"method", "GET"}, {"status", "200"}};
  EXPECT_EQ(Sample(m, "magcal_http_requests", "magcal_http_requests_total", livez), 3.0);
  const std::string latency = "magcal_http_request_duration_seconds";
  EXPECT_EQ(Sample(m, latency, latency + "_count", livez), 3.0);
  json livez_inf = livez;
  livez_inf["le"] = "+Inf";
  EXPECT_EQ(Sample(m, latency, latency + "_bucket", livez_inf), 3.0);
  EXPECT_GT(Sample(m, latency, latency + "_sum", livez), 0.0);
  EXPECT_EQ(Sample(m, "magcal_http_requests", "magcal_http_requests_total",
                   {{"route", "unmatched"}, {"method", "GET"}, {"status", "404"}}),
            1.0);
  const json submit = {
      {"route", "/v1/sensors/{serial}/calibrations"}, {"method", "POST"}, {"status", "201"}};
  EXPECT_EQ(Sample(m, "magcal_http_requests", "magcal_http_requests_total", submit), 2.0);

  EXPECT_EQ(Sample(m, "magcal_calibrations", "magcal_calibrations_total",
                   {{"method", "robust"}, {"status", "accepted"}}),
            1.0);
  EXPECT_EQ(Sample(m, "magcal_calibrations", "magcal_calibrations_total",
                   {{"method", "robust"}, {"status", "rejected"}}),
            1.0);
  const std::string solve = "magcal_solve_duration_seconds";
  EXPECT_EQ(Sample(m, solve, solve + "_count", {{"method", "robust"}}), 2.0);
  EXPECT_GT(Sample(m, solve, solve + "_sum", {{"method", "robust"}}), 0.0);
  const std::string db = "magcal_database_duration_seconds";
  EXPECT_EQ(Sample(m, db, db + "_count", {{"operation", "add_calibration"}}), 2.0);
  // The buckets are cumulative: 14 finite bounds from 0.5 ms to 10 s, then +Inf.
  double previous = 0.0;
  int buckets = 0;
  for (const json& s : m[db]["samples"]) {
    if (s["name"] != db + "_bucket" || s["labels"]["operation"] != "add_calibration") continue;
    EXPECT_GE(s["value"].get<double>(), previous) << s.dump();
    previous = s["value"].get<double>();
    ++buckets;
  }
  EXPECT_EQ(buckets, 15);
  EXPECT_EQ(previous, 2.0);
}

}  // namespace
}  // namespace magcal::testing
