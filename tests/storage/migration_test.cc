// Schema migrations: from an empty database, from an older schema (version 2's zlib rows
// readable after 0003 admits zstd), and the refusal of a database written by a newer magcal.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>

#include "legacy_zlib.h"
#include "magcal/storage/migrations.h"
#include "magcal/storage/sqlite_store.h"
#include "store_test_util.h"

namespace magcal::storage {
namespace {

int UserVersion(const std::string& path) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &st, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_step(st), SQLITE_ROW);
  const int v = sqlite3_column_int(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return v;
}

/// The first value of the first row of `sql` on a connection of its own, as text.
std::string QueryRaw(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  std::string out;
  if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0) != nullptr) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

void ExecRaw(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

TEST(Migrations, AreNumberedConsecutivelyFromOne) {
  const auto all = Migrations();
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(LatestSchemaVersion(), static_cast<int>(all.size()));
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].version, static_cast<int>(i + 1));
    EXPECT_EQ(std::stoi(std::string(all[i].name.substr(0, 4))), all[i].version);
    EXPECT_NE(all[i].sql.find(';'), std::string_view::npos) << all[i].name;
  }
  EXPECT_NE(all[0].sql.find("CREATE TABLE raw_samples"), std::string_view::npos);
  EXPECT_NE(all[1].sql.find("CREATE TABLE api_keys"), std::string_view::npos);
}

TEST(Migrations, BringAnEmptyFileToTheLatestSchema) {
  testing::TempDir dir;
  const std::string path = dir / "new.db";
  {
    auto store = SqliteStore::Open({path, 1, 1000});
    EXPECT_TRUE(store->Health().ready());
  }
  EXPECT_EQ(UserVersion(path), LatestSchemaVersion());
  // Opening again applies nothing and keeps the version.
  auto store = SqliteStore::Open({path, 1, 1000});
  EXPECT_EQ(store->SchemaVersion(), LatestSchemaVersion());
}

TEST(Migrations, UpgradeAVersionOneDatabaseKeepingItsData) {
  testing::TempDir dir;
  const std::string path = dir / "v1.db";
  ExecRaw(path, std::string(Migrations()[0].sql) +
                    "; PRAGMA user_version = 1;"
                    "INSERT INTO sensors (serial, first_seen_us) VALUES ('OLD-1', 1000000);");
  ASSERT_EQ(UserVersion(path), 1);
  auto store = SqliteStore::Open({path, 1, 1000});
  EXPECT_EQ(store->SchemaVersion(), LatestSchemaVersion());
  const auto old = store->FindSensor("OLD-1");
  ASSERT_TRUE(old);
  EXPECT_EQ(old->first_seen, store::FromUnixMicros(1000000));
  // The tables of later migrations work.
  const auto key = store->CreateApiKey(store::Role::kAdmin, "after upgrade");
  EXPECT_TRUE(store->Authenticate(key.token));
  EXPECT_EQ(store
                ->AddCalibration(testing::MakeCalibration("OLD-1", true, 1), testing::Render,
                                 std::nullopt)
                .calibration.version,
            1);
}

// A file as magcal wrote it at schema version 2 (`sql_0001` as the schema's first migration),
// with one calibration whose raw samples `body` are a zlib row.
void WriteVersionTwoFile(const std::string& path, std::string_view sql_0001,
                         const std::string& body) {
  ExecRaw(path, std::string(sql_0001) + ";" + std::string(Migrations()[1].sql) +
                    "; PRAGMA user_version = 2;" +
                    testing::OldCalibrationSql("OLD-2", "old-zlib-1", body, Sha256Hex(body),
                                               "X'" + testing::Hex(testing::OldZlib(body)) + "'"));
}

TEST(Migrations, UpgradeAVersionTwoDatabaseKeepingItsZlibRowsReadableAndAdmittingZstd) {
  testing::TempDir dir;
  const std::string path = dir / "v2.db";
  const std::string old_body = testing::SampleCsv(11, 3000);
  WriteVersionTwoFile(path, Migrations()[0].sql, old_body);
  ASSERT_EQ(UserVersion(path), 2);
  // A connection that had the file open before the upgrade, with the old schema loaded.
  sqlite3* early = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &early), SQLITE_OK);
  sqlite3_busy_timeout(early, 5000);
  ASSERT_EQ(sqlite3_exec(early, "SELECT count(*) FROM raw_samples", nullptr, nullptr, nullptr),
            SQLITE_OK);

  auto store = SqliteStore::Open({path, 1, 1000});
  EXPECT_EQ(store->SchemaVersion(), LatestSchemaVersion());
  const auto old = store->FindRawSamples("old-zlib-1");
  ASSERT_TRUE(old);
  EXPECT_TRUE(old->bytes == old_body);
  const std::string new_body = testing::SampleCsv(12, 3000);
  auto c = testing::MakeCalibration("OLD-2", true, 12);
  c.samples.bytes = new_body;
  const auto added = store->AddCalibration(c, testing::Render, std::nullopt).calibration;
  EXPECT_TRUE(store->FindRawSamples(added.id)->bytes == new_body);
  EXPECT_EQ(QueryRaw(path,
                     "SELECT group_concat(codec, ',') FROM (SELECT codec FROM "
                     "raw_samples ORDER BY calibration_seq)"),
            "zlib,zstd");
  EXPECT_NE(QueryRaw(path, "SELECT sql FROM sqlite_schema WHERE name = 'raw_samples'")
                .find("CHECK (codec IN ('identity', 'zlib', 'zstd'))"),
            std::string::npos);
  EXPECT_EQ(store->IntegrityCheck(), "ok");

  // The early connection sees the new constraint too (the runner bumped the schema cookie),
  // and the constraint still refuses other names.
  const auto insert = [&](const std::string& codec) {
    const std::string sql =
        "BEGIN; INSERT INTO raw_samples VALUES ((SELECT max(seq) + 1 FROM "
        "calibrations), 'text/csv', '', '" +
        codec + "', 0, 'x', X''); ROLLBACK;";
    const int rc = sqlite3_exec(early, sql.c_str(), nullptr, nullptr, nullptr);
    sqlite3_exec(early, "ROLLBACK", nullptr, nullptr, nullptr);
    return rc;
  };
  EXPECT_EQ(insert("zstd"), SQLITE_OK) << sqlite3_errmsg(early);
  EXPECT_EQ(insert("lz4"), SQLITE_CONSTRAINT);
  sqlite3_close(early);
}

// A file at schema version 4 with a station history: 0005 numbers each series in time order
// (a failed run in none), the counts from every start are right, and a run stored after the
// upgrade continues its series.
TEST(Migrations, UpgradeAVersionFourDatabaseNumberingItsStationSeries) {
  testing::TempDir dir;
  const std::string path = dir / "v4.db";
  const auto runs = testing::OldStationHistory();
  std::string sql;
  for (std::size_t v = 0; v < 4; ++v) sql += std::string(Migrations()[v].sql) + ";";
  ExecRaw(path, sql + "PRAGMA user_version = 4;" +
                    testing::OldStationHistorySql(
                        runs, "X'" + testing::Hex(testing::OldZlib("")) + "'", "1", "0"));
  ASSERT_EQ(UserVersion(path), 4);
  auto store = SqliteStore::Open({path, 1, 1000});
  EXPECT_EQ(store->SchemaVersion(), LatestSchemaVersion());
  EXPECT_EQ(QueryRaw(path,
                     "SELECT group_concat(coalesce(series_ordinal, '-'), ',') FROM (SELECT "
                     "series_ordinal FROM station_runs ORDER BY created_us)"),
            testing::OrdinalsText(testing::SeriesOrdinals(runs)));
  testing::ExpectOldHistoryCounted(*store, runs);
  store::StationRunQuery q;
  q.station_id = "line2-table1";
  const std::int64_t before = store->CountStationRuns(q);
  auto c = testing::MakeCalibration("P-NEW", true, 1);
  c.station_id = "line2-table1";
  c.station_run = store::StationRunKind::kProduction;
  store->AddCalibration(c, testing::Render, std::nullopt);
  EXPECT_EQ(store->CountStationRuns(q), before + 1);
  EXPECT_EQ(
      QueryRaw(path, "SELECT series_ordinal FROM station_runs ORDER BY created_us DESC LIMIT 1"),
      std::to_string(before + 1));
  // The numbering left the rows as immutable as they were.
  EXPECT_NE(QueryRaw(path,
                     "SELECT sql FROM sqlite_schema WHERE name = "
                     "'station_runs_are_immutable'"),
            "");
}

TEST(Migrations, AZstdMigrationThatCannotFindTheCodecConstraintChangesNothing) {
  // A version-2 file whose raw_samples text is not 0001_initial.sql's (edited by hand): the
  // migration must fail, name itself, and leave the file at version 2.
  testing::TempDir dir;
  const std::string path = dir / "edited.db";
  std::string sql_0001(Migrations()[0].sql);
  const std::string line = "codec TEXT NOT NULL CHECK (codec IN ('identity', 'zlib')),";
  const std::size_t at = sql_0001.find(line);
  ASSERT_NE(at, std::string::npos);
  sql_0001.replace(at, line.size(), "codec TEXT NOT NULL CHECK (codec IN ('zlib', 'identity')),");
  WriteVersionTwoFile(path, sql_0001, testing::SampleCsv(1, 100));
  const std::string schema_before =
      QueryRaw(path, "SELECT group_concat(sql, ';') FROM sqlite_schema");
  try {
    SqliteStore::Open({path, 1, 1000});
    FAIL() << "the migration succeeded without finding the constraint";
  } catch (const store::StorageError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("migration 0003_zstd_codec"), std::string::npos) << msg;
    EXPECT_NE(msg.find("raw_samples_admits_zstd"), std::string::npos) << msg;
  }
  EXPECT_EQ(UserVersion(path), 2);
  EXPECT_EQ(QueryRaw(path, "SELECT group_concat(sql, ';') FROM sqlite_schema"), schema_before);
  EXPECT_EQ(QueryRaw(path, "PRAGMA integrity_check"), "ok");
}

TEST(Migrations, RefuseADatabaseNewerThanThisBinaryNamingBothVersions) {
  testing::TempDir dir;
  const std::string path = dir / "future.db";
  const int future = LatestSchemaVersion() + 5;
  ExecRaw(path, "CREATE TABLE from_the_future (x INTEGER); PRAGMA user_version = " +
                    std::to_string(future) + ";");
  try {
    SqliteStore::Open({path, 1, 1000});
    FAIL() << "a too-new database was opened";
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("schema version " + std::to_string(future)), std::string::npos) << msg;
    EXPECT_NE(msg.find("up to " + std::to_string(LatestSchemaVersion())), std::string::npos) << msg;
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
  }
  EXPECT_EQ(UserVersion(path), future);  // untouched
}

TEST(Migrations, RefuseAFileThatIsNotADatabase) {
  testing::TempDir dir;
  const std::string path = dir / "junk.db";
  std::ofstream(path) << std::string(4096, 'x');
  try {
    SqliteStore::Open({path, 1, 1000});
    FAIL() << "a non-database file was opened";
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable);
    EXPECT_EQ(e.backend_code(), SQLITE_NOTADB);
  }
}

TEST(SqliteStoreOptions, InvalidOptionsAreRefusedUpFront) {
  std::string why;
  EXPECT_FALSE((SqliteStoreOptions{"", 4, 1000}.IsValid(&why)));
  EXPECT_NE(why.find("path"), std::string::npos);
  EXPECT_FALSE((SqliteStoreOptions{"x.db", 0, 1000}.IsValid(&why)));
  EXPECT_NE(why.find("reader_connections"), std::string::npos);
  EXPECT_TRUE((SqliteStoreOptions{":memory:", 4, 1000}.IsValid(nullptr)));
  EXPECT_THROW(SqliteStore::Open({"", 4, 1000}), magcal::Error);
}

TEST(SqliteStore, FailsToOpenInAMissingDirectoryWithTheSqliteCode) {
  try {
    SqliteStore::Open({"/nonexistent-magcal-dir/x.db", 1, 1000});
    FAIL();
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable);
    EXPECT_EQ(e.backend_code() & 0xff, SQLITE_CANTOPEN);
    EXPECT_NE(std::string(e.what()).find("/nonexistent-magcal-dir/x.db"), std::string::npos);
  }
}

}  // namespace
}  // namespace magcal::storage
