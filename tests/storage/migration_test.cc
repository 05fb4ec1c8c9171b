// Schema migrations: from an empty database, from an older schema, and the refusal of a
// database written by a newer magcal.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>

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
    EXPECT_NE(all[i].sql.find("CREATE TABLE"), std::string_view::npos);
  }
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
  EXPECT_TRUE((SqliteStoreOptions{":memory:", 4, 1000}.IsValid()));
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
