// `magcal-server migrate-store --from FILE.db --to postgresql://…`, black-box: a server on an
// SQLite file stores accepted and rejected calibrations (some with Idempotency-Key), keys
// (one revoked, the station key bound to its station) and a station's check standard, runs and
// events; every resource is recorded over HTTP; after the migration a server on the
// PostgreSQL database (tests/storage/postgres_test_server.h, loopback only) must answer every
// one identically (bodies, ETags, content types, page tokens, the station's charts and status),
// authenticate the same keys (the station key still bound: posting as another station is 403),
// replay an idempotent retry and give a new calibration the next version; raw samples stored
// by earlier versions as zlib rows are carried as they are, next to the zstd rows. A second
// migration into the now non-empty database, and a source that is no database, fail clearly and
// change nothing. Every loop is bounded.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibration_bodies.h"
#include "legacy_zlib.h"
#include "magcal/common/digest.h"
#include "magcal/sim/simulator.h"
#include "magcal/testing/server_process.h"
#include "magcal/wire/calibration_request.h"
#include "postgres_test_server.h"

namespace magcal::testing {
namespace {

using nlohmann::json;
using storage::testing::PostgresTestServer;

const auto* const kEnvironment =
    ::testing::AddGlobalTestEnvironment(new storage::testing::PostgresEnvironment);

std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

std::string CreateKey(const std::string& db, const std::string& role) {
  const RunResult r = RunServerCommand({"keys", "create", "--role", role, "--db", db});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return Trimmed(r.out);
}

httplib::Headers Auth(const std::string& token) { return {{"Authorization", "Bearer " + token}}; }

/// Status, ETag, Content-Type and body of one GET: what a client sees of a resource.
std::string Fetch(const ServerProcess& s, const std::string& path, httplib::Headers headers) {
  auto res = s.Client()->Get(path.c_str(), headers);
  if (!res) return "no answer";
  std::string body = res->body;
  if (res->get_header_value("Content-Type") == "application/problem+json") {
    json problem = json::parse(body);
    problem.erase("request_id");  // one per request, by design
    body = problem.dump();
  }
  return std::to_string(res->status) + "\n" + res->get_header_value("ETag") + "\n" +
         res->get_header_value("Content-Type") + "\n" + body;
}

/// Every page of a listing (at most 50), each recorded under its own path.
void FetchPages(const ServerProcess& s, const std::string& path, const std::string& token,
                std::map<std::string, std::string>& out) {
  std::string page_path = path;
  for (int page = 0; page < 50; ++page) {
    const std::string got = Fetch(s, page_path, Auth(token));
    out[page_path] = got;
    auto res = s.Client()->Get(page_path.c_str(), Auth(token));
    if (!res || res->status != 200) return;
    const json j = json::parse(res->body);
    if (!j.contains("next_page_token")) return;
    page_path = path + "&page_token=" + j["next_page_token"].get<std::string>();
  }
  ADD_FAILURE() << path << ": more than 50 pages";
}

/// Every resource of the stored calibrations, sensors, parameter sets and keys.
std::map<std::string, std::string> Record(const ServerProcess& s, const std::string& admin,
                                          const std::vector<std::string>& ids,
                                          const std::map<std::string, int>& accepted) {
  std::map<std::string, std::string> out;
  for (const std::string& id : ids) {
    out["/v1/calibrations/" + id] = Fetch(s, "/v1/calibrations/" + id, Auth(admin));
    const std::string samples = "/v1/calibrations/" + id + "/samples";
    out[samples] = Fetch(s, samples, Auth(admin));
    httplib::Headers csv = Auth(admin);
    csv.emplace("Accept", "text/csv");
    out["csv " + samples] = Fetch(s, samples, csv);
  }
  for (const auto& [serial, n] : accepted) {
    const std::string base = "/v1/sensors/" + serial;
    out[base + "/parameters"] = Fetch(s, base + "/parameters", Auth(admin));
    for (int v = 1; v <= n + 1; ++v) {
      const std::string p = base + "/parameters?version=" + std::to_string(v);
      out[p] = Fetch(s, p, Auth(admin));
    }
    FetchPages(s, base + "/calibrations?page_size=2", admin, out);
  }
  FetchPages(s, "/v1/sensors?page_size=1", admin, out);
  FetchPages(s, "/v1/parameters?page_size=1", admin, out);
  out["/v1/keys"] = Fetch(s, "/v1/keys", Auth(admin));
  for (const char* path :
       {"/v1/stations", "/v1/stations/line2-table1", "/v1/stations/line2-table1?points=all"}) {
    out[path] = Fetch(s, path, Auth(admin));
  }
  return out;
}

struct Posted {
  std::string serial, body, key;
  std::string answer;  // the first answer's body
};

class MigrateStore : public ::testing::Test {
 protected:
  void SetUp() override {
    target_ = PostgresTestServer::Instance().CreateDatabase();
    db_ = dir_ / "magcal.db";
  }

  /// Keys (one revoked) and calibrations on the SQLite file; records every resource.
  void StoreOnSqlite() {
    admin_ = CreateKey(db_, "admin");
    const RunResult bound = RunServerCommand(
        {"keys", "create", "--role", "station", "--station", "line2-table1", "--db", db_});
    ASSERT_EQ(bound.exit_code, 0) << bound.err;
    station_ = Trimmed(bound.out);
    reader_ = CreateKey(db_, "reader");
    const std::string reader_id = reader_.substr(0, reader_.find('.'));
    ASSERT_EQ(RunServerCommand({"keys", "revoke", reader_id, "--db", db_}).exit_code, 0);
    ServerProcess::Options o;
    o.directory = dir_.path();
    ServerProcess sqlite(o);
    json rejected = json::parse(CalibrationBody(ReducedRun(9), "linear"));
    rejected["gates"] = {{"coverage", 0.999}};
    const std::vector<Posted> plan = {
        {"SN-MIG-1", CalibrationBody(ReducedRun(1), "linear"), "key-1", ""},
        {"SN-MIG-1", CalibrationBody(ReducedRun(2), "linear"), "", ""},
        {"SN-MIG-1", rejected.dump(), "key-rejected", ""},
        {"SN-MIG-1", CalibrationBody(ReducedRun(3), "linear"), "", ""},
        {"SN-MIG-2", CalibrationBody(ReducedRun(4), "linear"), "key-2", ""},
        {"SN-MIG-3", rejected.dump(), "", ""},
    };
    accepted_ = {{"SN-MIG-1", 0}, {"SN-MIG-2", 0}, {"SN-MIG-3", 0}};
    for (Posted p : plan) {
      auto res = Post(sqlite, p);
      ASSERT_TRUE(res);
      ASSERT_EQ(res->status, 201) << res->body;
      const json c = json::parse(res->body);
      ids_.push_back(c["id"].get<std::string>());
      if (c["status"] == "accepted") ++accepted_[p.serial];
      p.answer = res->body;
      posted_.push_back(p);
      if (posted_.size() == 1) {  // SN-MIG-1 is calibrated: the station's check standard
        auto cs = sqlite.Client()->Post("/v1/stations/line2-table1/check-standards", Auth(admin_),
                                        R"({"serial": "SN-MIG-1", "interval_days": 7})",
                                        "application/json");
        ASSERT_TRUE(cs);
        ASSERT_EQ(cs->status, 201) << cs->body;
      }
    }
    auto action = sqlite.Client()->Post("/v1/stations/line2-table1/actions", Auth(admin_),
                                        R"({"text": "encoder cleaned", "who": "A. Operator"})",
                                        "application/json");
    ASSERT_TRUE(action);
    ASSERT_EQ(action->status, 201) << action->body;
    ASSERT_EQ(json::parse(posted_[2].answer)["status"], "rejected");
    before_ = Record(sqlite, admin_, ids_, accepted_);
    ASSERT_EQ(sqlite.Terminate(), 0);
  }

  httplib::Result Post(const ServerProcess& s, const Posted& p) const {
    httplib::Headers h = Auth(station_);
    if (!p.key.empty()) h.emplace("Idempotency-Key", p.key);
    return s.Client()->Post(("/v1/sensors/" + p.serial + "/calibrations").c_str(), h, p.body,
                            "application/json");
  }

  [[nodiscard]] RunResult Migrate() const {
    return RunServerCommand({"migrate-store", "--from", db_, "--to", target_});
  }
  /// One SQL script on the source file, by a connection of the test's own (the store's
  /// triggers still apply unless it drops them).
  int ExecOnSource(const char* sql) const {
    sqlite3* handle = nullptr;
    if (sqlite3_open(db_.c_str(), &handle) != SQLITE_OK) return SQLITE_CANTOPEN;
    const int rc = sqlite3_exec(handle, sql, nullptr, nullptr, nullptr);
    sqlite3_close(handle);
    return rc;
  }

  std::string target_, db_, admin_, station_, reader_;
  TempDir dir_{"magcal-migrate"};
  std::vector<Posted> posted_;
  std::vector<std::string> ids_;
  std::map<std::string, int> accepted_;
  std::map<std::string, std::string> before_;
};

/// Turns the raw samples of the first calibration into a row as versions before schema 3 wrote
/// it (codec 'zlib', the body deflated at level 1), by SQL with the immutability trigger lifted.
void MakeFirstRawRowZlib(const std::string& db, const std::string& id, const std::string& body) {
  sqlite3* handle = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &handle), SQLITE_OK);
  const std::string where = "WHERE calibration_seq = (SELECT seq FROM calibrations WHERE id = '" +
                            id + "') AND codec = 'zstd' AND sha256 = '" + Sha256Hex(body) + "'";
  const std::string sql =
      "DROP TRIGGER raw_samples_are_immutable;"
      "UPDATE raw_samples SET codec = 'zlib', data = X'" +
      storage::testing::Hex(storage::testing::OldZlib(body)) + "' " + where +
      ";CREATE TRIGGER raw_samples_are_immutable BEFORE UPDATE ON raw_samples "
      "BEGIN SELECT RAISE(ABORT, 'raw samples are immutable'); END;";
  EXPECT_EQ(sqlite3_exec(handle, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(handle);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(handle,
                               "SELECT group_concat(codec, ',') FROM (SELECT codec FROM "
                               "raw_samples ORDER BY calibration_seq)",
                               -1, &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, 0))),
            "zlib,zstd,zstd,zstd,zstd,zstd");
  sqlite3_finalize(st);
  sqlite3_close(handle);
}

TEST_F(MigrateStore, EveryResourceIsIdenticalOnPostgresAfterTheMigration) {
  ASSERT_NO_FATAL_FAILURE(StoreOnSqlite());
  ASSERT_NO_FATAL_FAILURE(MakeFirstRawRowZlib(db_, ids_.front(), posted_.front().body));
  const RunResult m = Migrate();
  ASSERT_EQ(m.exit_code, 0) << m.err;
  std::printf("%s", m.out.c_str());
  EXPECT_NE(m.out.find("copied and verified 6 calibrations (4 accepted"), std::string::npos)
      << m.out;
  EXPECT_NE(m.out.find("3 idempotency records, 3 API keys (1 revoked), 1 check standards, 6 "
                       "station runs, 2 station events"),
            std::string::npos)
      << m.out;
  const std::string& password = PostgresTestServer::Instance().password();
  EXPECT_EQ(m.out.find(password), std::string::npos) << "the password was printed";
  EXPECT_EQ(m.err.find(password), std::string::npos) << "the password was printed";

  ServerProcess::Options o;
  o.db = target_;
  ServerProcess postgres(o);
  const std::map<std::string, std::string> after = Record(postgres, admin_, ids_, accepted_);
  ASSERT_EQ(after.size(), before_.size());
  for (const auto& [path, answer] : before_) {
    EXPECT_EQ(after.at(path), answer) << path << " differs after the migration";
  }
  // The station key authenticates, the revoked one does not.
  auto ok = postgres.Client()->Get("/v1/sensors/SN-MIG-1/parameters", Auth(station_));
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  auto refused = postgres.Client()->Get("/v1/sensors/SN-MIG-1/parameters", Auth(reader_));
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 401);
  // The station key is still bound to its station: posting as another is 403 naming both.
  auto elsewhere = Post(postgres, {"SN-MIG-1", StationBody(6, false, "line9"), "", ""});
  ASSERT_TRUE(elsewhere);
  EXPECT_EQ(elsewhere->status, 403) << elsewhere->body;
  EXPECT_NE(elsewhere->body.find("line9"), std::string::npos) << elsewhere->body;
  // A new station event is numbered after the migrated ones.
  auto action = postgres.Client()->Post("/v1/stations/line2-table1/actions", Auth(admin_),
                                        R"({"text": "after the move", "who": "B. Engineer"})",
                                        "application/json");
  ASSERT_TRUE(action);
  EXPECT_EQ(action->status, 201) << action->body;
  // An idempotent retry of a migrated request returns the first answer.
  for (const Posted& p : posted_) {
    if (p.key.empty()) continue;
    auto again = Post(postgres, p);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->body, p.answer) << p.key;
  }
  // A new calibration gets the next version, and lists first.
  auto next = Post(postgres, {"SN-MIG-1", CalibrationBody(ReducedRun(5), "linear"), "", ""});
  ASSERT_TRUE(next);
  ASSERT_EQ(next->status, 201) << next->body;
  EXPECT_EQ(json::parse(next->body)["version"], accepted_["SN-MIG-1"] + 1);
  auto listed = postgres.Client()->Get("/v1/sensors/SN-MIG-1/calibrations", Auth(admin_));
  ASSERT_TRUE(listed);
  EXPECT_EQ(json::parse(listed->body)["items"][0]["id"], json::parse(next->body)["id"]);
}

TEST_F(MigrateStore, ASecondMigrationIntoTheNowNonEmptyTargetFailsAndChangesNothing) {
  ASSERT_NO_FATAL_FAILURE(StoreOnSqlite());
  ASSERT_EQ(Migrate().exit_code, 0);
  ServerProcess::Options o;
  o.db = target_;
  ServerProcess postgres(o);
  const std::map<std::string, std::string> migrated = Record(postgres, admin_, ids_, accepted_);
  const RunResult again = Migrate();
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.err.find("is not empty: it holds 6 calibrations, 3 API keys"), std::string::npos)
      << again.err;
  EXPECT_EQ(again.err.find(PostgresTestServer::Instance().password()), std::string::npos)
      << "the password was printed";
  EXPECT_EQ(Record(postgres, admin_, ids_, accepted_), migrated);
}

// Products move too (docs/spec/api.md §11): the product's effective set with its lineage, its
// installations and their raw samples, and the acceptance checks of the product and of its
// sensor answer the same on PostgreSQL, and the next installation takes the next version.
TEST_F(MigrateStore, ProductsWithTheirInstallationsAndChecksAnswerTheSameAfterTheMigration) {
  ASSERT_NO_FATAL_FAILURE(StoreOnSqlite());
  std::string sensor;
  for (const auto& [serial, n] : accepted_)
    if (n > 0) sensor = serial;
  ASSERT_FALSE(sensor.empty());
  sim::PoseRunOptions poses;
  poses.poses = 12;
  poses.samples_per_pose = 5;
  poses.seed = 8;
  std::vector<std::string> paths = {"/v1/products/PR-M/parameters",
                                    "/v1/products/PR-M/installations", "/v1/products/PR-M/checks",
                                    "/v1/sensors/" + sensor + "/checks"};
  std::map<std::string, std::string> before;
  {
    ServerProcess::Options o;
    o.db = db_;
    ServerProcess sqlite(o);
    const auto post = [&](const std::string& path, const std::string& body) {
      auto res = sqlite.Client()->Post(path, Auth(station_), body, "application/json");
      EXPECT_TRUE(res && res->status == 201) << path << ": " << (res ? res->body : "no answer");
      return res ? json::parse(res->body) : json();
    };
    const json inst =
        post("/v1/products/PR-M/installations?sensor_serial=" + sensor, PosesBody(Installed(), {}));
    const json check = post("/v1/products/PR-M/checks", PosesBody(Installed(), poses));
    post("/v1/sensors/" + sensor + "/checks", PosesBody(Installed(), poses));
    ASSERT_TRUE(inst.contains("id") && check.contains("samples")) << inst.dump();
    paths.push_back("/v1/installations/" + inst["id"].get<std::string>() + "/samples");
    paths.push_back(check["samples"].get<std::string>());
    for (const std::string& path : paths) before[path] = Fetch(sqlite, path, Auth(admin_));
    ASSERT_EQ(sqlite.Terminate(), 0);
  }
  const RunResult m = Migrate();
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(m.out.find("1 installations, 2 acceptance checks"), std::string::npos) << m.out;
  ServerProcess::Options o;
  o.db = target_;
  ServerProcess postgres(o);
  for (const auto& [path, answer] : before) {
    EXPECT_EQ(Fetch(postgres, path, Auth(admin_)), answer)
        << path << " differs after the migration";
  }
  auto next =
      postgres.Client()->Post("/v1/products/PR-M/installations?sensor_serial=" + sensor,
                              Auth(station_), PosesBody(Installed(), {}), "application/json");
  ASSERT_TRUE(next);
  ASSERT_EQ(next->status, 201) << next->body;
  EXPECT_EQ(json::parse(next->body)["version"], 2);
}

// All or nothing: a source whose last calibration lost its raw samples (edited by other
// means) fails after the others were inserted, and the target keeps none of them.
TEST_F(MigrateStore, AFailureHalfwayLeavesTheTargetEmpty) {
  ASSERT_NO_FATAL_FAILURE(StoreOnSqlite());
  ASSERT_EQ(ExecOnSource("DROP TRIGGER raw_samples_are_never_deleted; DELETE FROM raw_samples "
                         "WHERE calibration_seq = (SELECT max(seq) FROM calibrations)"),
            SQLITE_OK);
  const RunResult m = Migrate();
  EXPECT_NE(m.exit_code, 0);
  EXPECT_NE(m.err.find("has no raw samples for calibration " + ids_.back()), std::string::npos)
      << m.err;
  const RunResult keys = RunServerCommand({"keys", "list", "--db", target_});
  EXPECT_EQ(keys.exit_code, 0) << keys.err;
  EXPECT_EQ(keys.out, "") << "keys were left in the target";
  ServerProcess::Options o;
  o.db = target_;
  ServerProcess postgres(o);  // no keys: open on loopback
  auto sensors = postgres.Client()->Get("/v1/sensors");
  ASSERT_TRUE(sensors);
  ASSERT_EQ(sensors->status, 200) << sensors->body;
  EXPECT_EQ(json::parse(sensors->body)["items"], json::array()) << "sensors were left";
  auto calibration = postgres.Client()->Get(("/v1/calibrations/" + ids_.front()).c_str());
  ASSERT_TRUE(calibration);
  EXPECT_EQ(calibration->status, 404) << "a calibration was left in the target";
}

// A thermal parameter set (docs/spec/api.md §10) moves with its plateaus: the sensor's current
// set, its pinned versions, the bulk listing and the stored model answer the same on PostgreSQL,
// and the next calibration takes the version after the thermal set's.
TEST_F(MigrateStore, AThermalSetMovesWithItsPlateausAndStaysTheCurrentSet) {
  const std::string query =
      "?latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01&model=igrf13&"
      "yaw_zero=geographic_north&method=robust";
  std::vector<std::string> plateaus;
  std::map<std::string, std::string> before;
  std::string model_id;
  {
    ServerProcess::Options o;
    o.directory = dir_.path();
    ServerProcess sqlite(o);  // no keys: open on loopback
    double previous = 20.0;
    std::uint64_t seed = 60;
    for (const double t : {-40.0, -10.0, 20.0, 50.0, 70.0}) {
      const std::string csv = wire::RenderSamplesCsv(
          sim::SimulateProtocol(sim::ErrorProfile{}, ThermalPlateauOptions(t, previous, ++seed))
              .table);
      auto res =
          sqlite.Client()->Post("/v1/sensors/SN-MIG-T/calibrations" + query, csv, "text/csv");
      ASSERT_TRUE(res);
      ASSERT_EQ(res->status, 201) << res->body.substr(0, 400);
      plateaus.push_back(json::parse(res->body)["id"].get<std::string>());
      previous = t;
    }
    auto fit = sqlite.Client()->Post("/v1/sensors/SN-MIG-T/thermal-models",
                                     json{{"calibrations", plateaus}, {"t0_C", 20}}.dump(),
                                     "application/json");
    ASSERT_TRUE(fit);
    ASSERT_EQ(fit->status, 201) << fit->body.substr(0, 400);
    model_id = json::parse(fit->body)["id"].get<std::string>();
    const std::vector<std::string> paths = {
        "/v1/sensors/SN-MIG-T/parameters", "/v1/sensors/SN-MIG-T/parameters?version=6",
        "/v1/sensors/SN-MIG-T", "/v1/parameters?page_size=10", "/v1/thermal-models/" + model_id};
    for (const std::string& path : paths) {
      before[path] = Fetch(sqlite, path, {});
    }
    ASSERT_NE(before["/v1/sensors/SN-MIG-T/parameters"].find("\"temperature\""), std::string::npos);
  }
  const RunResult m = Migrate();
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(m.out.find("1 thermal sets, 5 thermal set plateaus"), std::string::npos) << m.out;
  ServerProcess::Options o;
  o.db = target_;
  ServerProcess postgres(o);
  for (const auto& [path, answer] : before) {
    EXPECT_EQ(Fetch(postgres, path, {}), answer) << path << " differs after the migration";
  }
  const std::string csv = wire::RenderSamplesCsv(
      sim::SimulateProtocol(sim::ErrorProfile{}, ThermalPlateauOptions(std::nullopt, 20.0, 70))
          .table);
  auto next = postgres.Client()->Post("/v1/sensors/SN-MIG-T/calibrations" + query, csv, "text/csv");
  ASSERT_TRUE(next);
  ASSERT_EQ(next->status, 201) << next->body.substr(0, 400);
  EXPECT_EQ(json::parse(next->body)["version"], 7);
}

TEST_F(MigrateStore, ASourceThatIsNoDatabaseFailsClearly) {
  const std::filesystem::path& dir = dir_.path();
  const std::string& target = target_;
  const std::string text = (dir / "notes.db").string();
  std::ofstream(text) << "these are not the droids you are looking for\n";
  RunResult r = RunServerCommand({"migrate-store", "--from", text, "--to", target});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("is not a magcal SQLite database"), std::string::npos) << r.err;

  // An empty file is an SQLite database without magcal's schema.
  const std::string empty = (dir / "empty.db").string();
  std::ofstream{empty};
  r = RunServerCommand({"migrate-store", "--from", empty, "--to", target});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("it has no magcal schema"), std::string::npos) << r.err;

  const std::string missing = (dir / "missing.db").string();
  r = RunServerCommand({"migrate-store", "--from", missing, "--to", target});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no such file"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(missing)) << "the missing source was created";

  // A target that is no PostgreSQL connection string is refused as well.
  r = RunServerCommand({"migrate-store", "--from", text, "--to", (dir / "x.db").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--to must be a PostgreSQL connection string"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace magcal::testing
