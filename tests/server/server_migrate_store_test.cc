// `magcal-server migrate-store --from FILE.db --to postgresql://…`, black-box: a server on an
// SQLite file stores accepted and rejected calibrations (some with Idempotency-Key) and keys
// (one revoked); every resource is recorded over HTTP; after the migration a server on the
// PostgreSQL database (tests/storage/postgres_test_server.h, loopback only) must answer every
// one identically (bodies, ETags, content types, page tokens), authenticate the same keys,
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
#include "magcal/testing/server_process.h"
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
    station_ = CreateKey(db_, "station");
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
    }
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
  EXPECT_NE(m.out.find("3 idempotency records, 3 API keys (1 revoked)"), std::string::npos)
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

// Products are not copied yet: a source holding an installation is refused, nothing written.
TEST_F(MigrateStore, ASourceWithProductsIsRefusedAndTheTargetStaysEmpty) {
  ASSERT_NO_FATAL_FAILURE(StoreOnSqlite());
  std::string sensor;
  for (const auto& [serial, n] : accepted_)
    if (n > 0) sensor = serial;
  ASSERT_FALSE(sensor.empty());
  {
    ServerProcess::Options o;
    o.db = db_;
    ServerProcess sqlite(o);
    auto res =
        sqlite.Client()->Post("/v1/products/PR-M/installations?sensor_serial=" + sensor,
                              Auth(station_), PosesBody(Installed(), {}), "application/json");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 201) << res->body;
    ASSERT_EQ(sqlite.Terminate(), 0);
  }
  const RunResult r = Migrate();
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("the source holds 1 installations and 0 acceptance checks"),
            std::string::npos)
      << r.err;
  ServerProcess::Options o;
  o.db = target_;
  ServerProcess postgres(o);
  auto listed = postgres.Client()->Get("/v1/sensors", Auth(admin_));
  ASSERT_TRUE(listed);
  EXPECT_EQ(json::parse(listed->body)["items"].size(), 0U) << listed->body;
}

// All or nothing: a source whose last calibration lost its raw samples (edited by other
// means) fails after the others were inserted, and the target keeps none of them.
TEST_F(MigrateStore, AFailureHalfwayLeavesTheTargetEmpty) {
  ASSERT_NO_FATAL_FAILURE(StoreOnSqlite());
  sqlite3* handle = nullptr;
  ASSERT_EQ(sqlite3_open(db_.c_str(), &handle), SQLITE_OK);
  const int rc = sqlite3_exec(handle,
                              "DROP TRIGGER raw_samples_are_never_deleted; DELETE FROM raw_samples "
                              "WHERE calibration_seq = (SELECT max(seq) FROM calibrations)",
                              nullptr, nullptr, nullptr);
  sqlite3_close(handle);
  ASSERT_EQ(rc, SQLITE_OK);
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
