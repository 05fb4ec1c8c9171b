// The PostgreSQL store as several replicas use it: two stores (two pools, like two server
// processes) on one database, bounded waits for connections and locks, an outage of the
// server and the recovery after it, and connection strings whose password never shows.

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include "magcal/storage/postgres_store.h"
#include "postgres_test_server.h"
#include "store_concurrency.h"
#include "store_test_util.h"

namespace magcal::storage::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;

class PostgresReplicaTest : public PostgresDatabaseTest {
 protected:
  std::unique_ptr<PostgresStore> Open(int pool_size = 4, int acquire_timeout_ms = 5000,
                                      int statement_timeout_ms = 30000) const {
    PostgresStoreOptions o;
    o.conninfo = conninfo_;
    o.pool_size = pool_size;
    o.acquire_timeout_ms = acquire_timeout_ms;
    // Generous: SCRAM authentication is slow under valgrind or a sanitizer, and a refused
    // connection (the server down) fails at once anyway.
    o.connect_timeout_s = 10;
    o.statement_timeout_ms = statement_timeout_ms;
    return PostgresStore::Open(o);
  }
};

TEST_F(PostgresReplicaTest, EightWritersAndEightReadersKeepVersionsGaplessAndReadsWhole) {
  auto store = Open(8);
  CheckConcurrentWritersAndReaders(*store);
}

TEST_F(PostgresReplicaTest, TwoInstancesWritingTheSameSerialsGetVersionsOneToN) {
  auto a = Open();
  auto b = Open();
  constexpr int kThreads = 8;
  constexpr int kPerThread = 12;
  std::mutex mu;
  std::map<std::string, std::vector<std::int64_t>> versions;
  std::vector<std::string> failures;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      store::Store& store = t % 2 == 0 ? static_cast<store::Store&>(*a) : *b;
      for (int i = 0; i < kPerThread; ++i) {
        const std::string serial = (i + t) % 2 == 0 ? "R-1" : "R-2";
        try {
          const auto r = store.AddCalibration(MakeCalibration(serial, true, t * 100 + i), Render,
                                              std::nullopt);
          std::lock_guard<std::mutex> lock(mu);
          versions[serial].push_back(r.calibration.version.value_or(-1));
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(mu);
          failures.push_back(e.what());
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& f : failures) ADD_FAILURE() << f;
  std::size_t total = 0;
  for (auto& [serial, v] : versions) {
    std::sort(v.begin(), v.end());
    for (std::size_t k = 0; k < v.size(); ++k) {
      ASSERT_EQ(v[k], static_cast<std::int64_t>(k + 1)) << serial;
    }
    total += v.size();
    EXPECT_EQ(a->FindCurrentParameters(serial)->version, static_cast<std::int64_t>(v.size()));
    EXPECT_EQ(b->FindSensor(serial)->calibration_count, static_cast<std::int64_t>(v.size()));
  }
  EXPECT_EQ(total, static_cast<std::size_t>(kThreads * kPerThread));
  // Stored times strictly increase in commit order across both instances.
  const auto page = a->ListCalibrations("R-1", {"", 1000});
  for (std::size_t k = 1; k < page.items.size(); ++k) {
    EXPECT_LT(page.items[k].created_at, page.items[k - 1].created_at);
  }
}

TEST_F(PostgresReplicaTest, ARetriedIdempotencyKeyOnTheOtherInstanceGetsTheFirstAnswer) {
  auto a = Open();
  auto b = Open();
  const store::NewIdempotency key{"K", "retry-1", "sha256:body", 201};
  const auto first = a->AddCalibration(MakeCalibration("K", true, 1), Render, key);
  const auto again = b->AddCalibration(MakeCalibration("K", true, 2), Render, key);
  EXPECT_FALSE(first.replayed);
  EXPECT_TRUE(again.replayed);
  EXPECT_EQ(again.calibration.id, first.calibration.id);
  EXPECT_EQ(again.calibration.document, first.calibration.document);
  ASSERT_TRUE(again.idempotency);
  EXPECT_EQ(again.idempotency->answer_body, first.calibration.document);
  // The same key sent to both instances at once: one calibration, the other a replay.
  const store::NewIdempotency racing{"K", "race-1", "sha256:body", 201};
  store::AddCalibrationResult ra, rb;
  std::thread ta([&] { ra = a->AddCalibration(MakeCalibration("K", true, 3), Render, racing); });
  std::thread tb([&] { rb = b->AddCalibration(MakeCalibration("K", true, 4), Render, racing); });
  ta.join();
  tb.join();
  EXPECT_EQ(ra.calibration.id, rb.calibration.id);
  EXPECT_NE(ra.replayed, rb.replayed);
  EXPECT_EQ(a->FindSensor("K")->calibration_count, 2);
}

TEST_F(PostgresReplicaTest, WaitsForAConnectionOrTheWriteLockAreBounded) {
  // Another session holds the write lock, as a stuck replica would.
  PGconn* holder = PQconnectdb(conninfo_.c_str());
  ASSERT_EQ(PQstatus(holder), CONNECTION_OK);
  PQclear(PQexec(holder, "BEGIN"));
  PQclear(PQexec(holder, "SELECT pg_advisory_xact_lock(7881694499408969730)"));  // kWriteLockKey
  auto store = Open(/*pool_size=*/1, /*acquire_timeout_ms=*/300, /*statement_timeout_ms=*/1500);
  std::string writer_error;
  const auto start = steady_clock::now();
  std::thread writer([&] {
    try {
      store->AddCalibration(MakeCalibration("W", true, 1), Render, std::nullopt);
    } catch (const store::StorageError& e) {
      writer_error = e.what();
    }
  });
  std::this_thread::sleep_for(milliseconds(300));  // the writer now holds the only connection
  try {
    store->FindSensor("W");
    ADD_FAILURE() << "a call got a connection from a pool of one that was in use";
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("no PostgreSQL connection came free"), std::string::npos)
        << e.what();
  }
  writer.join();
  EXPECT_LT(steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_NE(writer_error.find("write lock"), std::string::npos) << writer_error;
  EXPECT_NE(writer_error.find("57014"), std::string::npos) << writer_error;  // statement timeout
  PQclear(PQexec(holder, "ROLLBACK"));
  PQfinish(holder);
  // The store recovers: the lock is free, the connection came back clean.
  EXPECT_EQ(store->AddCalibration(MakeCalibration("W", true, 2), Render, std::nullopt)
                .calibration.version,
            1);
}

TEST_F(PostgresReplicaTest, HealthGoesUnhealthyWhileTheServerIsDownAndRecoversAfterIt) {
  auto store = Open(2, 2000);
  ASSERT_TRUE(store->Health().ready());
  store->AddCalibration(MakeCalibration("H", true, 1), Render, std::nullopt);
  PostgresTestServer& server = PostgresTestServer::Instance();
  server.Stop();
  auto start = steady_clock::now();
  const store::StoreHealth down = store->Health();
  EXPECT_FALSE(down.open);
  EXPECT_FALSE(down.ready());
  EXPECT_FALSE(down.detail.empty());
  EXPECT_EQ(down.detail.find(server.password()), std::string::npos) << down.detail;
  try {
    store->FindSensor("H");
    ADD_FAILURE() << "a read succeeded while the server was down";
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable) << e.what();
  }
  EXPECT_THROW(store->AddCalibration(MakeCalibration("H", true, 2), Render, std::nullopt),
               store::StorageError);
  EXPECT_LT(steady_clock::now() - start, std::chrono::seconds(15));

  server.Start();
  start = steady_clock::now();
  bool ready = false;
  for (int i = 0; i < 100 && !ready; ++i) {
    ready = store->Health().ready();
    if (!ready) std::this_thread::sleep_for(milliseconds(100));
  }
  EXPECT_TRUE(ready) << store->Health().detail;
  EXPECT_LT(steady_clock::now() - start, std::chrono::seconds(15));
  EXPECT_EQ(store->AddCalibration(MakeCalibration("H", true, 3), Render, std::nullopt)
                .calibration.version,
            2);
}

TEST(PostgresConninfo, ErrorsAndRedactedTargetsNeverContainThePassword) {
  PostgresTestServer* server = nullptr;
  try {
    server = &PostgresTestServer::Instance();
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const std::string wrong = "Wr0ng-Secret-4711";
  PostgresStoreOptions o;
  o.conninfo = server->Conninfo("postgres", &wrong);
  o.connect_timeout_s = 2;
  try {
    PostgresStore::Open(o);
    ADD_FAILURE() << "connected with a wrong password";
  } catch (const store::StorageError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.kind(), ErrorKind::kUnavailable);
    EXPECT_EQ(what.find(wrong), std::string::npos) << what;
    EXPECT_NE(what.find("127.0.0.1"), std::string::npos) << what;
    EXPECT_NE(what.find("password authentication failed"), std::string::npos) << what;
  }
  // A URI that libpq cannot parse: its message would quote it, password and all.
  o.conninfo = "postgresql://magcal:" + wrong + "@127.0.0.1:5432/db?nonsense_option=1";
  try {
    PostgresStore::Open(o);
    ADD_FAILURE() << "opened an unparsable URI";
  } catch (const magcal::Error& e) {
    EXPECT_EQ(std::string(e.what()).find(wrong), std::string::npos) << e.what();
  }
  const std::string uri = "postgresql://magcal:" + wrong + "@db.example:6543/magcal";
  EXPECT_EQ(RedactPostgresConninfo(uri), "host=db.example port=6543 dbname=magcal user=magcal");
  EXPECT_EQ(RedactPostgresConninfo("host=h dbname=d password=" + wrong), "host=h dbname=d");
}

TEST(PostgresConninfo, TellsConnectionStringsFromSqlitePaths) {
  EXPECT_TRUE(IsPostgresConninfo("postgresql://u@h/db"));
  EXPECT_TRUE(IsPostgresConninfo("postgres://h/db"));
  EXPECT_TRUE(IsPostgresConninfo("host=db dbname=magcal"));
  EXPECT_TRUE(IsPostgresConninfo("dbname=magcal"));
  EXPECT_FALSE(IsPostgresConninfo("var/magcal.db"));
  EXPECT_FALSE(IsPostgresConninfo(":memory:"));
  EXPECT_FALSE(IsPostgresConninfo("/data/postgres.db"));
}

}  // namespace
}  // namespace magcal::storage::testing
