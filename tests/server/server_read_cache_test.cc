// What GET answers may reuse (api/src/read_cache.h): a write through the server shows at
// once, a write by another process on the same database within --cache-ttl-ms, and
// --cache-ttl-ms 0 asks the store every time. Against the real binary.

#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "calibration_bodies.h"
#include "magcal/testing/server_process.h"

namespace magcal::testing {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kField = "/v1/field?latitude_deg=30&longitude_deg=104&date=2020-01-01";

std::string Token(const RunResult& r) {
  std::string token = r.out;
  while (!token.empty() && (token.back() == '\n' || token.back() == '\r')) token.pop_back();
  return token;
}

httplib::Headers Bearer(const std::string& token) { return {{"Authorization", "Bearer " + token}}; }

int Status(const ServerProcess& server, const char* path, const httplib::Headers& h = {}) {
  auto res = server.Client()->Get(path, h);
  return res ? res->status : -1;
}

/// Milliseconds until GET `path` answers `want` (polled every 10 ms, at most 5 s), or -1.
double MsUntilStatus(const ServerProcess& server, const char* path, int want,
                     const httplib::Headers& h = {}) {
  const auto start = Clock::now();
  while (Clock::now() - start < std::chrono::seconds(5)) {
    if (Status(server, path, h) == want) {
      return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return -1.0;
}

ServerProcess::Options WithTtl(const TempDir& dir, const char* ttl_ms) {
  ServerProcess::Options o;
  o.directory = dir.path();
  o.extra_args = {"--cache-ttl-ms", ttl_ms};
  return o;
}

TEST(ReadCache, AKeyMadeOrRevokedThroughTheServerCountsAtOnce) {
  const TempDir dir("magcal-cache-keys");
  ServerProcess server(WithTtl(dir, "60000"));  // a long ttl: only invalidation can help
  ASSERT_EQ(Status(server, kField), 200);       // open mode: no key yet, loopback
  ASSERT_EQ(Status(server, kField), 200);       // (and the answer "no keys" is cached)
  auto made =
      server.Client()->Post("/v1/keys", R"({"role":"admin","label":"first"})", "application/json");
  ASSERT_TRUE(made);
  ASSERT_EQ(made->status, 201) << made->body;
  const std::string admin = json::parse(made->body)["token"].get<std::string>();
  EXPECT_EQ(Status(server, kField), 401) << "open mode outlived the first key";
  EXPECT_EQ(Status(server, kField, Bearer(admin)), 200);

  made = server.Client()->Post("/v1/keys", Bearer(admin), R"({"role":"reader","label":"r"})",
                               "application/json");
  ASSERT_TRUE(made);
  ASSERT_EQ(made->status, 201) << made->body;
  const json reader = json::parse(made->body);
  const std::string token = reader["token"].get<std::string>();
  EXPECT_EQ(Status(server, kField, Bearer(token)), 200);  // verified, and remembered
  auto gone = server.Client()->Delete(("/v1/keys/" + reader["id"].get<std::string>()).c_str(),
                                      Bearer(admin));
  ASSERT_TRUE(gone);
  ASSERT_EQ(gone->status, 204) << gone->body;
  EXPECT_EQ(Status(server, kField, Bearer(token)), 401) << "a revoked key was still let in";
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(ReadCache, KeysChangedByAnotherProcessCountWithinTheTtl) {
  const TempDir dir("magcal-cache-ttl");
  ServerProcess server(WithTtl(dir, "300"));
  ASSERT_EQ(Status(server, kField), 200);  // open mode, remembered for 300 ms
  const RunResult made =
      RunServerCommand({"keys", "create", "--role", "reader", "--db", server.db_path().string()});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const double closed_ms = MsUntilStatus(server, kField, 401);
  ASSERT_GE(closed_ms, 0.0) << "open mode never ended after a key was created on the database";
  EXPECT_LE(closed_ms, 300.0 + 1500.0);  // the ttl, and room for a loaded (sanitized) CI run
  const std::string token = Token(made);
  ASSERT_EQ(Status(server, kField, Bearer(token)), 200);  // now remembered for 300 ms
  const RunResult revoked = RunServerCommand(
      {"keys", "revoke", token.substr(0, token.find('.')), "--db", server.db_path().string()});
  ASSERT_EQ(revoked.exit_code, 0) << revoked.err;
  const double refused_ms = MsUntilStatus(server, kField, 401, Bearer(token));
  ASSERT_GE(refused_ms, 0.0) << "a key revoked on the database was let in for 5 s";
  EXPECT_LE(refused_ms, 300.0 + 1500.0);
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(ReadCache, WithTtlZeroAnotherProcessesKeyCountsOnTheNextRequest) {
  const TempDir dir("magcal-cache-zero");
  ServerProcess server(WithTtl(dir, "0"));
  ASSERT_EQ(Status(server, kField), 200);
  const RunResult made =
      RunServerCommand({"keys", "create", "--role", "reader", "--db", server.db_path().string()});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  EXPECT_EQ(Status(server, kField), 401);
  const std::string token = Token(made);
  ASSERT_EQ(Status(server, kField, Bearer(token)), 200);
  ASSERT_EQ(RunServerCommand({"keys", "revoke", token.substr(0, token.find('.')), "--db",
                              server.db_path().string()})
                .exit_code,
            0);
  EXPECT_EQ(Status(server, kField, Bearer(token)), 401);
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(ReadCache, ANewCalibrationIsTheCurrentParameterSetAtOnce) {
  const TempDir dir("magcal-cache-params");
  ServerProcess server(WithTtl(dir, "60000"));
  const char* current = "/v1/sensors/SN-CACHE/parameters";
  auto post = [&](std::uint64_t seed) {
    auto res = server.Client()->Post("/v1/sensors/SN-CACHE/calibrations",
                                     CalibrationBody(ReducedRun(seed)), "application/json");
    EXPECT_TRUE(res && res->status == 201) << (res ? res->body : "no answer");
  };
  post(11);
  auto first = server.Client()->Get(current);
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 200) << first->body;
  EXPECT_EQ(json::parse(first->body)["version"], 1);
  const std::string etag = first->get_header_value("ETag");
  auto again = server.Client()->Get(current, {{"If-None-Match", etag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);

  post(12);
  auto second = server.Client()->Get(current);
  ASSERT_TRUE(second);
  ASSERT_EQ(second->status, 200);
  EXPECT_EQ(json::parse(second->body)["version"], 2) << "the cache answered the old version";
  EXPECT_NE(second->get_header_value("ETag"), etag);
  auto stale = server.Client()->Get(current, {{"If-None-Match", etag}});
  ASSERT_TRUE(stale);
  EXPECT_EQ(stale->status, 200) << "the old ETag still matched after a new version";
  // A pinned version is the same bytes whenever it is asked, from the cache or not.
  auto pinned = server.Client()->Get("/v1/sensors/SN-CACHE/parameters?version=1");
  ASSERT_TRUE(pinned);
  ASSERT_EQ(pinned->status, 200);
  EXPECT_EQ(pinned->body, first->body);
  EXPECT_EQ(pinned->get_header_value("ETag"), etag);
  EXPECT_EQ(Status(server, "/v1/sensors/SN-CACHE/parameters?version=3"), 404);
  EXPECT_EQ(server.Terminate(), 0);
}

}  // namespace
}  // namespace magcal::testing
