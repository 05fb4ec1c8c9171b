// Crash safety: a child process writing calibrations is killed with SIGKILL at random
// moments. After each kill the database passes PRAGMA integrity_check and every write the
// child had acknowledged (reported through a pipe after AddCalibration returned, i.e.
// after COMMIT) is present and intact. SIGKILL leaves the OS page cache alone, so this
// tests SQLite's atomic commit and our transaction boundaries, not power loss.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <map>
#include <random>

#include "magcal/storage/sqlite_store.h"
#include "store_test_util.h"

namespace magcal::storage {
namespace {

constexpr int kKills = 24;
const char* const kSerial = "CRASH-1";

// One acknowledgement: fixed size, so a pipe write (< PIPE_BUF) is atomic.
struct Ack {
  std::int32_t seed;
  std::int64_t version;  // 0 for a rejected calibration
  char id[33];
};

int RowsFor(int seed) { return 200 + (seed * 131) % 3000; }

// The child: open the store and write until killed. Never returns.
[[noreturn]] void WriteUntilKilled(const std::string& path, int first_seed, int ack_fd) {
  try {
    auto store = SqliteStore::Open({path, 1, 10000});
    for (int seed = first_seed;; ++seed) {
      const bool accepted = seed % 5 != 0;
      const auto r = store->AddCalibration(
          testing::MakeCalibration(kSerial, accepted, seed, RowsFor(seed)), testing::Render,
          store::NewIdempotency{kSerial, std::string("k") + std::to_string(seed), "f", 201});
      Ack ack{};
      ack.seed = seed;
      ack.version = r.calibration.version.value_or(0);
      std::memcpy(ack.id, r.calibration.id.c_str(), 33);
      if (::write(ack_fd, &ack, sizeof ack) != static_cast<ssize_t>(sizeof ack)) ::_exit(3);
    }
  } catch (...) {
    ::_exit(2);
  }
}

TEST(SqliteStoreCrashSafety, AcknowledgedWritesSurviveSigkillAtRandomMoments) {
  testing::TempDir dir;
  const std::string path = dir / "crash.db";
  std::mt19937 rng(20261213);
  std::uniform_int_distribution<int> delay_us(0, 40000);
  std::map<int, Ack> acknowledged;
  int killed_while_writing = 0;

  for (int round = 0; round < kKills; ++round) {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      WriteUntilKilled(path, 1 + round * 100000, fds[1]);
    }
    ::close(fds[1]);
    Ack ack{};
    int acks_this_round = 0;
    // Odd rounds kill at a random moment after the fork (possibly while the child opens or
    // migrates the database); even rounds first wait for the child's first commit, so that
    // the kill lands in the middle of its stream of writes.
    if (round % 2 == 0) {
      pollfd pfd{fds[0], POLLIN, 0};
      ASSERT_EQ(::poll(&pfd, 1, 10000), 1) << "the writer acknowledged nothing within 10 s";
      ASSERT_EQ(::read(fds[0], &ack, sizeof ack), static_cast<ssize_t>(sizeof ack));
      acknowledged[ack.seed] = ack;
      ++acks_this_round;
    }
    ::usleep(static_cast<useconds_t>(delay_us(rng)));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status))
        << "the writer exited by itself with status " << WEXITSTATUS(status);
    while (::read(fds[0], &ack, sizeof ack) == static_cast<ssize_t>(sizeof ack)) {
      acknowledged[ack.seed] = ack;
      ++acks_this_round;
    }
    ::close(fds[0]);
    if (acks_this_round > 0) ++killed_while_writing;

    auto store = SqliteStore::Open({path, 1, 10000});
    ASSERT_EQ(store->IntegrityCheck(), "ok") << "after kill " << round;
    for (const auto& [seed, a] : acknowledged) {
      const auto c = store->FindCalibration(a.id);
      ASSERT_TRUE(c) << "acknowledged calibration " << a.id << " lost after kill " << round;
      EXPECT_EQ(c->version.value_or(0), a.version);
      const auto expected = testing::MakeCalibration(kSerial, a.version != 0, seed, RowsFor(seed));
      EXPECT_EQ(c->parameters.model.matrix, expected.parameters.model.matrix);
      EXPECT_EQ(c->document,
                testing::ExpectedDocument(expected, {a.id, c->version, c->created_at}));
      const auto raw = store->FindRawSamples(a.id);
      ASSERT_TRUE(raw);
      EXPECT_TRUE(raw->bytes == expected.samples.bytes) << "raw samples of " << a.id;
      const auto idem = store->FindIdempotency(kSerial, "k" + std::to_string(seed));
      ASSERT_TRUE(idem);
      EXPECT_EQ(idem->calibration_id, a.id);
    }
    // Committed but unacknowledged writes may exist too; versions stay 1..n without gaps.
    const auto sensor = store->FindSensor(kSerial);
    if (sensor && sensor->current_version) {
      for (std::int64_t v = 1; v <= *sensor->current_version; ++v) {
        ASSERT_TRUE(store->FindParameters(kSerial, v)) << "version " << v << " missing";
      }
      EXPECT_FALSE(store->FindParameters(kSerial, *sensor->current_version + 1));
    }
  }
  // Every even round saw at least one commit before its kill.
  EXPECT_GE(killed_while_writing, kKills / 2);
  EXPECT_GE(acknowledged.size(), static_cast<std::size_t>(kKills / 2));
}

}  // namespace
}  // namespace magcal::storage
