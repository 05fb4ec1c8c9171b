// 8 writer threads and 8 reader threads on one database file: no SQLITE_BUSY escapes,
// versions per serial are exactly 1..n, and a reader never sees half a calibration
// (store_concurrency.h; the same check runs on PostgreSQL in postgres_store_test.cc).

#include <gtest/gtest.h>

#include "magcal/storage/sqlite_store.h"
#include "store_concurrency.h"
#include "store_test_util.h"

namespace magcal::storage {
namespace {

TEST(SqliteStoreConcurrency, EightWritersAndEightReadersKeepVersionsGaplessAndReadsWhole) {
  testing::TempDir dir;
  auto store = SqliteStore::Open({dir / "concurrent.db", 4, 10000});
  testing::CheckConcurrentWritersAndReaders(*store);
  EXPECT_EQ(store->IntegrityCheck(), "ok");
}

}  // namespace
}  // namespace magcal::storage
