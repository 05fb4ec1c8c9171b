#pragma once
// A bounded pool of PostgreSQL connections: at most `size` open at once, each lent to one
// caller at a time. Connections are opened when needed (so the pool reconnects by itself
// once the server is back) and dropped when they come back broken or inside a transaction;
// a broken one also drops every idle one, which a server restart has broken as well.

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <vector>

#include "postgres_connection.h"

namespace magcal::storage::pg {

class Pool {
 public:
  class Lease {
   public:
    Lease(Pool& pool, std::unique_ptr<Connection> connection, bool reused)
        : pool_(&pool), connection_(std::move(connection)), reused_(reused) {}
    ~Lease() {
      if (connection_) pool_->Release(std::move(connection_));
    }
    Lease(Lease&& other) noexcept = default;
    Lease& operator=(Lease&&) = delete;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;

    Connection& operator*() const { return *connection_; }
    Connection* operator->() const { return connection_.get(); }
    /// True if the connection had served an earlier caller (it may have gone stale since).
    [[nodiscard]] bool reused() const { return reused_; }

   private:
    Pool* pool_;
    std::unique_ptr<Connection> connection_;
    bool reused_;
  };

  Pool(ConnectSettings settings, int size, std::chrono::milliseconds acquire_timeout);

  /// An idle connection, or a new one if fewer than `size` are open. Waits at most the
  /// acquire timeout for one to come free; throws StorageError (kUnavailable) after that,
  /// or if connecting fails.
  Lease Acquire();

  [[nodiscard]] const ConnectSettings& settings() const { return settings_; }

 private:
  void Release(std::unique_ptr<Connection> connection);

  ConnectSettings settings_;
  int size_;
  std::chrono::milliseconds acquire_timeout_;
  std::mutex mutex_;
  std::condition_variable available_;
  std::vector<std::unique_ptr<Connection>> idle_;
  int open_ = 0;  // lent, idle and being opened
};

}  // namespace magcal::storage::pg
