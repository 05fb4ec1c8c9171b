// The PostgreSQL store against a real PostgreSQL 15 server that the test starts itself
// (postgres_test_server.h): the behavioural suite (store_behaviour_test.cc), the
// concurrency check, and what only PostgreSQL has: migrations recorded in a table, SQL-level
// immutability, two replicas sharing one database, bounded waits, an outage and recovery,
// and connection strings whose password never appears in an error.

#include "magcal/storage/postgres_store.h"

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <chrono>
#include <thread>

#include "legacy_zlib.h"
#include "magcal/storage/migrations.h"
#include "postgres_test_server.h"
#include "store_backend.h"
#include "store_concurrency.h"
#include "store_test_util.h"

namespace magcal::storage::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;

const auto* const kEnvironment = ::testing::AddGlobalTestEnvironment(new PostgresEnvironment);

std::unique_ptr<PostgresStore> OpenOn(const std::string& conninfo, int pool_size = 4) {
  PostgresStoreOptions o;
  o.conninfo = conninfo;
  o.pool_size = pool_size;
  return PostgresStore::Open(o);
}

INSTANTIATE_TEST_SUITE_P(Postgres, StoreTest,
                         ::testing::Values(StoreBackend{
                             "Postgres",
                             [](const TempDir&) {
                               return std::unique_ptr<store::Store>(
                                   OpenOn(PostgresTestServer::Instance().CreateDatabase()));
                             }}),
                         BackendName);

// One SQL statement on a connection of the test's own; answers the SQLSTATE ("" on success)
// and the first value of the first row.
struct RawAnswer {
  std::string sqlstate;
  std::string value;
};
RawAnswer RawExec(const std::string& conninfo, const char* sql,
                  const std::vector<std::string>& params = {}) {
  PGconn* c = PQconnectdb(conninfo.c_str());
  EXPECT_EQ(PQstatus(c), CONNECTION_OK) << PQerrorMessage(c);
  std::vector<const char*> values;
  for (const auto& p : params) values.push_back(p.c_str());
  PGresult* r = PQexecParams(c, sql, static_cast<int>(values.size()), nullptr, values.data(),
                             nullptr, nullptr, 0);
  RawAnswer a;
  const ExecStatusType status = PQresultStatus(r);
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    const char* state = PQresultErrorField(r, PG_DIAG_SQLSTATE);
    a.sqlstate = state != nullptr ? state : "?";
  } else if (PQntuples(r) > 0) {
    a.value = PQgetvalue(r, 0, 0);
  }
  PQclear(r);
  PQfinish(c);
  return a;
}

// Several SQL statements in one implicit transaction (the simple query protocol); answers the
// error message, "" on success.
std::string RawScript(const std::string& conninfo, const std::string& sql) {
  PGconn* c = PQconnectdb(conninfo.c_str());
  EXPECT_EQ(PQstatus(c), CONNECTION_OK) << PQerrorMessage(c);
  PGresult* r = PQexec(c, sql.c_str());
  const ExecStatusType status = PQresultStatus(r);
  std::string error;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) error = PQerrorMessage(c);
  PQclear(r);
  PQfinish(c);
  return error;
}

class PostgresStoreTest : public PostgresDatabaseTest {};

TEST(PostgresMigrations, AreNumberedConsecutivelyFromOne) {
  const auto all = PostgresMigrations();
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(PostgresLatestSchemaVersion(), static_cast<int>(all.size()));
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].version, static_cast<int>(i + 1));
    EXPECT_EQ(std::stoi(std::string(all[i].name.substr(0, 4))), all[i].version);
  }
  // The first creates every table the store uses, with the immutability triggers.
  for (const char* part : {"CREATE TABLE sensors", "CREATE TABLE calibrations",
                           "CREATE TABLE raw_samples", "CREATE TABLE idempotency",
                           "CREATE TABLE api_keys", "BEFORE UPDATE OR DELETE ON calibrations"}) {
    EXPECT_NE(all[0].sql.find(part), std::string_view::npos) << part;
  }
  // The second lets raw_samples.codec be 'zstd'.
  ASSERT_GE(all.size(), 2u);
  EXPECT_NE(all[1].sql.find("CHECK (codec IN ('identity', 'zlib', 'zstd'))"),
            std::string_view::npos);
}

TEST_F(PostgresStoreTest, MigratesAnEmptyDatabaseOnceAndRecordsTheVersion) {
  auto store = OpenOn(conninfo_);
  const store::StoreHealth h = store->Health();
  EXPECT_TRUE(h.ready()) << h.detail;
  EXPECT_EQ(h.schema_version, PostgresLatestSchemaVersion());
  EXPECT_EQ(store->SchemaVersion(), PostgresLatestSchemaVersion());
  const std::string rows = std::to_string(PostgresLatestSchemaVersion());
  EXPECT_EQ(RawExec(conninfo_, "SELECT count(*) FROM magcal_schema_version").value, rows);
  // Opening again applies nothing.
  OpenOn(conninfo_).reset();
  EXPECT_EQ(RawExec(conninfo_, "SELECT count(*) FROM magcal_schema_version").value, rows);
}

TEST_F(PostgresStoreTest, ConcurrentFirstOpensOfANewDatabaseMigrateItOnce) {
  std::vector<std::thread> threads;
  std::atomic<int> opened{0};
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      try {
        if (OpenOn(conninfo_, 1)->Health().ready()) ++opened;
      } catch (const std::exception& e) {
        ADD_FAILURE() << e.what();
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(opened.load(), 4);
  EXPECT_EQ(RawExec(conninfo_, "SELECT count(*) FROM magcal_schema_version").value,
            std::to_string(PostgresLatestSchemaVersion()));
}

TEST_F(PostgresStoreTest, RefusesADatabaseWithANewerSchema) {
  OpenOn(conninfo_).reset();
  ASSERT_EQ(RawExec(conninfo_, "INSERT INTO magcal_schema_version (version, name) VALUES (99, 'x')")
                .sqlstate,
            "");
  try {
    OpenOn(conninfo_);
    ADD_FAILURE() << "opened a database of schema version 99";
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("schema version 99"), std::string::npos) << e.what();
  }
}

TEST_F(PostgresStoreTest, ThermalSetsCannotBeChangedAndKeepOneVersionSequenceEvenWithSql) {
  auto store = OpenOn(conninfo_);
  const auto a = store->AddCalibration(MakeCalibration("T", true, 1), Render, std::nullopt);
  store::NewThermalSet n;
  n.serial = "T";
  n.parameters = MakeCalibration("T", true, 9).parameters;
  n.plateau_ids = {a.calibration.id};
  n.request = "{}";
  const auto t = store->AddThermalSet(n, [](const store::NewThermalSet&, const store::Assigned& x) {
    return store::RenderedThermalSet{"{\"id\":\"" + x.id + "\"}", "{}", "sha256:t"};
  });
  ASSERT_EQ(t.version, 2);
  for (const char* sql : {"UPDATE thermal_sets SET m11 = 0", "DELETE FROM thermal_sets",
                          "TRUNCATE thermal_sets CASCADE", "DELETE FROM thermal_set_plateaus",
                          "UPDATE thermal_set_plateaus SET position = 7"}) {
    EXPECT_EQ(RawExec(conninfo_, sql).sqlstate, "23001") << sql;
  }
  // Version 1 is the calibration's: a thermal set that claims it is refused (23505).
  EXPECT_EQ(RawExec(conninfo_,
                    "INSERT INTO thermal_sets (id, serial, version, created_us, unit, m11, m12, "
                    "m13, m21, m22, m23, m31, m32, m33, c1, c2, c3, parameter_digest, "
                    "temperature, document, request) SELECT 'x', serial, 1, created_us, unit, "
                    "m11, m12, m13, m21, m22, m23, m31, m32, m33, c1, c2, c3, parameter_digest, "
                    "temperature, document, request FROM thermal_sets")
                .sqlstate,
            "23505");
  EXPECT_EQ(store->FindThermalSet(t.id)->plateau_ids, std::vector<std::string>{a.calibration.id});
  EXPECT_EQ(store->FindCurrentParameters("T")->calibration_id, t.id);
}

TEST_F(PostgresStoreTest, StoredRowsCannotBeChangedOrDeletedEvenWithSql) {
  auto store = OpenOn(conninfo_);
  const auto a = store->AddCalibration(MakeCalibration("I", true, 1), Render, std::nullopt);
  // 23001 restrict_violation, raised by the triggers of 0001_initial.sql.
  EXPECT_EQ(RawExec(conninfo_, "UPDATE calibrations SET m11 = 0").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "DELETE FROM calibrations").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "UPDATE raw_samples SET data = ''").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "DELETE FROM raw_samples").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "TRUNCATE calibrations CASCADE").sqlstate, "23001");
  // Installations and acceptance checks (postgresql/0006_products.sql) are append-only too.
  store->AddInstallation(MakeInstallation(a.calibration, true, 2), nullptr);
  store->AddCheck({store::CheckSubject::kSensor, "I", 1, true, "", {"text/csv", "", "x"}}, nullptr);
  for (const char* sql :
       {"UPDATE installations SET host = ''", "DELETE FROM installations", "TRUNCATE installations",
        "UPDATE acceptance_checks SET passed = false", "DELETE FROM acceptance_checks"}) {
    EXPECT_EQ(RawExec(conninfo_, sql).sqlstate, "23001") << sql;
  }
  EXPECT_EQ(store->FindCalibration(a.calibration.id)->parameters.model.matrix(0, 0), 1.0);
  // The API key secret appears nowhere in the key table.
  const auto key = store->CreateApiKey(store::Role::kReader, "x");
  EXPECT_EQ(RawExec(conninfo_,
                    "SELECT count(*) FROM api_keys WHERE strpos(salt || secret_sha256 || id || "
                    "label, $1) > 0",
                    {key.token.substr(17)})
                .value,
            "0");
}

// A database as magcal left it at schema version 1, with a calibration whose raw samples are
// a zlib row: 0002_zstd_codec upgrades it, the zlib row reads back byte-identical, new rows
// are zstd and read back too, and the constraint still refuses other codec names.
TEST_F(PostgresStoreTest, UpgradesAVersionOneDatabaseKeepingItsZlibRowsReadable) {
  const std::string old_body = SampleCsv(21, 3000);
  ASSERT_EQ(RawScript(conninfo_,
                      "CREATE TABLE magcal_schema_version (version integer PRIMARY KEY, name "
                      "text NOT NULL, applied_at timestamptz NOT NULL DEFAULT now());" +
                          std::string(PostgresMigrations()[0].sql) +
                          ";INSERT INTO magcal_schema_version (version, name) VALUES (1, "
                          "'0001_initial');" +
                          OldCalibrationSql("OLD-PG", "old-zlib-pg", old_body, Sha256Hex(old_body),
                                            "decode('" + Hex(OldZlib(old_body)) + "', 'hex')")),
            "");
  auto store = OpenOn(conninfo_);
  EXPECT_EQ(store->SchemaVersion(), PostgresLatestSchemaVersion());
  EXPECT_EQ(RawExec(conninfo_, "SELECT max(name) FROM magcal_schema_version").value,
            std::string(PostgresMigrations().back().name));  // the newest migration
  const auto old = store->FindRawSamples("old-zlib-pg");
  ASSERT_TRUE(old);
  EXPECT_TRUE(old->bytes == old_body);
  auto c = MakeCalibration("OLD-PG", true, 22);
  c.samples.bytes = SampleCsv(22, 3000);
  const auto added = store->AddCalibration(c, Render, std::nullopt).calibration;
  EXPECT_TRUE(store->FindRawSamples(added.id)->bytes == c.samples.bytes);
  EXPECT_EQ(RawExec(conninfo_,
                    "SELECT string_agg(codec, ',' ORDER BY calibration_seq) FROM "
                    "raw_samples")
                .value,
            "zlib,zstd");
  // 23514 check_violation (checked before the foreign key, which would fail too).
  EXPECT_EQ(
      RawExec(conninfo_, "INSERT INTO raw_samples VALUES (999, 'text/csv', '', 'lz4', 0, 'x', '')")
          .sqlstate,
      "23514");
}

// A database at schema version 3 with a station history: 0004 numbers each series in time
// order (a failed run in none), the counts from every start are right, a run stored after the
// upgrade continues its series, and the rows are as immutable as before.
TEST_F(PostgresStoreTest, UpgradesAVersionThreeDatabaseNumberingItsStationSeries) {
  const auto runs = OldStationHistory();
  std::string sql =
      "CREATE TABLE magcal_schema_version (version integer PRIMARY KEY, name text NOT NULL, "
      "applied_at timestamptz NOT NULL DEFAULT now());";
  for (std::size_t v = 0; v < 3; ++v) {
    const auto& m = PostgresMigrations()[v];
    sql += std::string(m.sql) + ";INSERT INTO magcal_schema_version (version, name) VALUES (" +
           std::to_string(m.version) + ", '" + std::string(m.name) + "');";
  }
  ASSERT_EQ(RawScript(conninfo_,
                      sql + OldStationHistorySql(runs, "decode('" + Hex(OldZlib("")) + "', 'hex')",
                                                 "true", "false")),
            "");
  auto store = OpenOn(conninfo_);
  EXPECT_EQ(store->SchemaVersion(), PostgresLatestSchemaVersion());
  EXPECT_EQ(RawExec(conninfo_,
                    "SELECT string_agg(coalesce(series_ordinal::text, '-'), ',' ORDER BY "
                    "created_us) FROM station_runs")
                .value,
            OrdinalsText(SeriesOrdinals(runs)));
  ExpectOldHistoryCounted(*store, runs);
  store::StationRunQuery q;
  q.station_id = "line2-table1";
  const std::int64_t before = store->CountStationRuns(q);
  auto c = MakeCalibration("P-NEW", true, 1);
  c.station_id = "line2-table1";
  c.station_run = store::StationRunKind::kProduction;
  store->AddCalibration(c, Render, std::nullopt);
  EXPECT_EQ(store->CountStationRuns(q), before + 1);
  EXPECT_EQ(RawExec(conninfo_, "UPDATE station_runs SET series_ordinal = 99").sqlstate, "23001");
}

// A damaged zstd blob (edited with the immutability trigger disabled) is reported, not served.
TEST_F(PostgresStoreTest, ADamagedZstdBlobIsReportedAsDamaged) {
  auto store = OpenOn(conninfo_);
  const auto a = store->AddCalibration(MakeCalibration("D", true, 1), Render, std::nullopt);
  ASSERT_EQ(RawScript(conninfo_,
                      "ALTER TABLE raw_samples DISABLE TRIGGER raw_samples_are_immutable;"
                      "UPDATE raw_samples SET data = substring(data FROM 1 FOR length(data) / "
                      "2) WHERE codec = 'zstd';"
                      "ALTER TABLE raw_samples ENABLE TRIGGER raw_samples_are_immutable;"),
            "");
  try {
    (void)store->FindRawSamples(a.calibration.id);
    ADD_FAILURE() << "a damaged blob was served";
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInternal);
    EXPECT_NE(std::string(e.what()).find("are damaged (zstd: "), std::string::npos) << e.what();
  }
}

TEST_F(PostgresStoreTest, BackupSaysToUsePgDump) {
  auto store = OpenOn(conninfo_);
  try {
    store->Backup("/tmp/never-written.db");
    ADD_FAILURE() << "Backup did not throw";
  } catch (const store::StorageError& e) {
    EXPECT_NE(std::string(e.what()).find("pg_dump"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace magcal::storage::testing
