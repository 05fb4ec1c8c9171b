#include "postgres_pool.h"

namespace magcal::storage::pg {

Pool::Pool(ConnectSettings settings, int size, std::chrono::milliseconds acquire_timeout)
    : settings_(std::move(settings)), size_(size), acquire_timeout_(acquire_timeout) {}

Pool::Lease Pool::Acquire() {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool ready = available_.wait_for(lock, acquire_timeout_,
                                         [this] { return !idle_.empty() || open_ < size_; });
  if (!ready) {
    throw store::StorageError(
        ErrorKind::kUnavailable,
        "no PostgreSQL connection came free within " + std::to_string(acquire_timeout_.count()) +
            " ms: all " + std::to_string(size_) +
            " connections of the pool are busy (raise the pool size or look for slow queries)",
        0);
  }
  if (!idle_.empty()) {
    std::unique_ptr<Connection> c = std::move(idle_.back());
    idle_.pop_back();
    return Lease(*this, std::move(c), true);
  }
  ++open_;
  lock.unlock();
  try {
    return Lease(*this, std::make_unique<Connection>(settings_), false);
  } catch (...) {
    lock.lock();
    --open_;
    lock.unlock();
    available_.notify_one();
    throw;
  }
}

void Pool::Release(std::unique_ptr<Connection> connection) {
  std::vector<std::unique_ptr<Connection>> dropped;  // closed outside the lock
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (connection->Usable() && connection->Idle()) {
      idle_.push_back(std::move(connection));
    } else {
      --open_;
      dropped.push_back(std::move(connection));
      if (!dropped.back()->Usable()) {
        // The server went away or restarted: the idle connections are as dead as this one.
        open_ -= static_cast<int>(idle_.size());
        for (auto& c : idle_) dropped.push_back(std::move(c));
        idle_.clear();
      }
    }
  }
  available_.notify_all();
}

}  // namespace magcal::storage::pg
