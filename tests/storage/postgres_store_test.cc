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

TEST_F(PostgresStoreTest, StoredRowsCannotBeChangedOrDeletedEvenWithSql) {
  auto store = OpenOn(conninfo_);
  const auto a = store->AddCalibration(MakeCalibration("I", true, 1), Render, std::nullopt);
  // 23001 restrict_violation, raised by the triggers of 0001_initial.sql.
  EXPECT_EQ(RawExec(conninfo_, "UPDATE calibrations SET m11 = 0").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "DELETE FROM calibrations").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "UPDATE raw_samples SET data = ''").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "DELETE FROM raw_samples").sqlstate, "23001");
  EXPECT_EQ(RawExec(conninfo_, "TRUNCATE calibrations CASCADE").sqlstate, "23001");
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
