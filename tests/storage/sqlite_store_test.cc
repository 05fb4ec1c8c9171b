// The SQLite store: the behavioural suite (store_behaviour_test.cc) on ":memory:" and on a
// file, and what only SQLite has (integrity check, Backup to a file, SQL on the file).

#include "magcal/storage/sqlite_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <set>

#include "legacy_zlib.h"
#include "magcal/storage/migrations.h"
#include "store_backend.h"
#include "store_test_util.h"

namespace magcal::storage {
namespace {

using store::CalibrationStatus;
using testing::MakeCalibration;
using testing::Render;
using testing::StoreTest;

class SqliteStoreTest : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    path_ = GetParam() ? dir_ / "magcal.db" : std::string(":memory:");
    store_ = SqliteStore::Open({path_, 2, 10000});
  }
  store::AddCalibrationResult Add(const std::string& serial, bool accepted, int seed,
                                  std::optional<store::NewIdempotency> idem = std::nullopt) {
    return store_->AddCalibration(MakeCalibration(serial, accepted, seed), Render, idem);
  }
  bool OnFile() const { return GetParam(); }

  testing::TempDir dir_;
  std::string path_;
  std::unique_ptr<SqliteStore> store_;
};

TEST_P(SqliteStoreTest, OpensAnEmptyDatabaseReadyAndAtTheLatestSchema) {
  const store::StoreHealth h = store_->Health();
  EXPECT_TRUE(h.ready()) << h.detail;
  EXPECT_EQ(h.schema_version, LatestSchemaVersion());
  EXPECT_EQ(store_->SchemaVersion(), LatestSchemaVersion());
  EXPECT_EQ(store_->IntegrityCheck(), "ok");
  EXPECT_FALSE(store_->FindSensor("S1"));
  EXPECT_FALSE(store_->FindCurrentParameters("S1"));
}

TEST_P(SqliteStoreTest, BackupWritesACompleteCopyAndRefusesToOverwrite) {
  const auto a = Add("B1", true, 1).calibration;
  store_->CreateApiKey(store::Role::kReader, "r");
  const std::string target = dir_ / "backup.db";
  store_->Backup(target);
  auto copy = SqliteStore::Open({target, 1, 1000});
  EXPECT_EQ(copy->IntegrityCheck(), "ok");
  const auto got = copy->FindCalibration(a.id);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->document, a.document);
  EXPECT_TRUE(copy->FindRawSamples(a.id)->bytes == MakeCalibration("B1", true, 1).samples.bytes);
  EXPECT_EQ(copy->CountActiveApiKeys(), 1);
  try {
    store_->Backup(target);
    ADD_FAILURE() << "overwrote an existing backup";
  } catch (const magcal::Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConflict);
    EXPECT_NE(std::string(e.what()).find(target), std::string::npos);
  }
}

TEST_P(SqliteStoreTest, StoredRowsCannotBeChangedOrDeletedEvenWithSql) {
  if (!OnFile()) GTEST_SKIP() << "needs a second connection to the same database";
  const auto a = Add("I", true, 1).calibration;
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_busy_timeout(db, 5000);
  EXPECT_EQ(sqlite3_exec(db, "UPDATE calibrations SET m11 = 0", nullptr, nullptr, nullptr),
            SQLITE_CONSTRAINT);
  EXPECT_EQ(sqlite3_exec(db, "DELETE FROM calibrations", nullptr, nullptr, nullptr),
            SQLITE_CONSTRAINT);
  EXPECT_EQ(sqlite3_exec(db, "DELETE FROM raw_samples", nullptr, nullptr, nullptr),
            SQLITE_CONSTRAINT);
  // Installations and acceptance checks (0007_products.sql) are append-only too.
  store_->AddInstallation(testing::MakeInstallation(a, true, 2), nullptr);
  store_->AddCheck({store::CheckSubject::kSensor, "I", 1, true, "", {"text/csv", "", "x"}},
                   nullptr);
  for (const char* sql :
       {"UPDATE installations SET host = ''", "DELETE FROM installations",
        "UPDATE acceptance_checks SET passed = 0", "DELETE FROM acceptance_checks"}) {
    EXPECT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_CONSTRAINT) << sql;
  }
  // The API key secret appears nowhere in the file's key table.
  const auto key = store_->CreateApiKey(store::Role::kReader, "x");
  const std::string secret = key.token.substr(17);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT count(*) FROM api_keys WHERE salt || secret_sha256 || id "
                               "|| label LIKE '%' || ?1 || '%'",
                               -1, &st, nullptr),
            SQLITE_OK);
  sqlite3_bind_text(st, 1, secret.c_str(), -1, SQLITE_TRANSIENT);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  EXPECT_EQ(store_->FindCalibration(a.id)->parameters.model.matrix(0, 0), 1.0);
}

/// A thermal set on plateau `plateau` (its document and block are opaque to the store).
store::NewThermalSet ThermalOn(const std::string& serial, const std::string& plateau) {
  store::NewThermalSet t;
  t.serial = serial;
  t.parameters = MakeCalibration(serial, true, 9).parameters;
  t.plateau_ids = {plateau};
  t.request = "{}";
  return t;
}
store::RenderedThermalSet OpaqueThermal(const store::NewThermalSet&, const store::Assigned& a) {
  return {"{\"id\":\"" + a.id + "\"}", "{}", "sha256:t"};
}

TEST_P(SqliteStoreTest, ThermalSetsCannotBeChangedAndKeepOneVersionSequenceEvenWithSql) {
  if (!OnFile()) GTEST_SKIP() << "needs a second connection to the same database";
  const auto a = Add("T", true, 1).calibration;
  const auto t = store_->AddThermalSet(ThermalOn("T", a.id), OpaqueThermal);
  ASSERT_EQ(t.version, 2);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_busy_timeout(db, 5000);
  for (const char* sql :
       {"UPDATE thermal_sets SET m11 = 0", "DELETE FROM thermal_sets",
        "UPDATE thermal_set_plateaus SET position = 7", "DELETE FROM thermal_set_plateaus",
        // version 1 is the calibration's: a second holder is refused
        "INSERT INTO thermal_sets (id, serial, version, created_us, unit, m11, "
        "m12, m13, m21, m22, m23, m31, m32, m33, c1, c2, c3, parameter_digest, "
        "temperature, document, request) SELECT 'x', serial, 1, created_us, "
        "unit, m11, m12, m13, m21, m22, m23, m31, m32, m33, c1, c2, c3, "
        "parameter_digest, temperature, document, request FROM thermal_sets"}) {
    EXPECT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_CONSTRAINT) << sql;
  }
  sqlite3_close(db);
  EXPECT_EQ(store_->FindThermalSet(t.id)->plateau_ids, std::vector<std::string>{a.id});
  EXPECT_EQ(store_->FindCurrentParameters("T")->calibration_id, t.id);
}

// Raw rows edited by SQL on the file (the immutability trigger dropped first): a zlib row as
// versions before schema 3 wrote it reads back byte-identical; a damaged zstd blob is
// reported as damaged, never served.
TEST_P(SqliteStoreTest, ZlibRowsReadBackAndDamagedZstdBlobsAreReported) {
  if (!OnFile()) GTEST_SKIP() << "needs a second connection to the same database";
  auto c = MakeCalibration("Z", true, 1);
  c.samples.bytes = testing::SampleCsv(4, 4000);
  const auto a = store_->AddCalibration(c, Render, std::nullopt).calibration;
  const auto b = Add("Z", true, 2).calibration;
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_busy_timeout(db, 5000);
  const auto exec = [&](const std::string& sql) {
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sql.substr(0, 200) << ": " << sqlite3_errmsg(db);
  };
  const std::string seq_of_a = "(SELECT seq FROM calibrations WHERE id = '" + a.id + "')";
  const std::string seq_of_b = "(SELECT seq FROM calibrations WHERE id = '" + b.id + "')";
  exec("DROP TRIGGER raw_samples_are_immutable");
  exec("UPDATE raw_samples SET codec = 'zlib', data = X'" +
       testing::Hex(testing::OldZlib(c.samples.bytes)) + "' WHERE calibration_seq = " + seq_of_a);
  // Half of b's zstd frame.
  exec(
      "UPDATE raw_samples SET data = substr(data, 1, length(data) / 2) WHERE codec = 'zstd' "
      "AND calibration_seq = " +
      seq_of_b);
  sqlite3_close(db);

  EXPECT_TRUE(store_->FindRawSamples(a.id)->bytes == c.samples.bytes);
  try {
    (void)store_->FindRawSamples(b.id);
    ADD_FAILURE() << "a damaged blob was served";
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInternal);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("the stored raw samples of calibration " + b.id + " are damaged (zstd: "),
              std::string::npos)
        << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sqlite, StoreTest,
    ::testing::Values(
        testing::StoreBackend{
            "Memory",
            [](const testing::TempDir&) {
              return std::unique_ptr<store::Store>(SqliteStore::Open({":memory:", 2, 10000}));
            }},
        testing::StoreBackend{"File",
                              [](const testing::TempDir& dir) {
                                return std::unique_ptr<store::Store>(
                                    SqliteStore::Open({dir / "magcal.db", 2, 10000}));
                              }}),
    testing::BackendName);

INSTANTIATE_TEST_SUITE_P(MemoryAndFile, SqliteStoreTest, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? "File" : "Memory"; });

}  // namespace
}  // namespace magcal::storage
