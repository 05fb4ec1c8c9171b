#pragma once
// Moves committed WAL frames into the database file on a thread of its own, so that the
// request that committed them does not wait for it. SQLite's automatic checkpoint runs in
// the committing connection after its COMMIT: after a calibration with 11 MB of raw
// samples that is another 11 MB written and fsynced inside the POST (half its time in the
// store). A commit is durable without it (synchronous=FULL fsyncs the WAL); the
// checkpoint only bounds the WAL's size, so it can run behind. PASSIVE: it never waits
// for, nor blocks, a reader or the writer. The store keeps the automatic checkpoint at a
// high mark as a backstop (sqlite_store.cc).

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace magcal::storage {

class Connection;

class WalCheckpointer {
 public:
  WalCheckpointer(const std::string& path, int flags, int busy_timeout_ms);
  ~WalCheckpointer();  ///< finishes a requested checkpoint, then stops
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;

  /// A transaction committed: checkpoint soon (requests while one runs fold into one).
  void Request();

 private:
  void Run();

  std::unique_ptr<Connection> connection_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool pending_ = false;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace magcal::storage
