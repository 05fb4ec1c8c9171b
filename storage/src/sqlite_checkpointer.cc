#include "sqlite_checkpointer.h"

#include "sqlite_connection.h"

namespace magcal::storage {

WalCheckpointer::WalCheckpointer(const std::string& path, int flags, int busy_timeout_ms)
    : connection_(std::make_unique<Connection>(path, flags, busy_timeout_ms)),
      thread_([this] { Run(); }) {}

WalCheckpointer::~WalCheckpointer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_one();
  thread_.join();
}

void WalCheckpointer::Request() {
  {
    std::lock_guard lock(mutex_);
    pending_ = true;
  }
  cv_.notify_one();
}

void WalCheckpointer::Run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return pending_ || stop_; });
    if (!pending_) return;
    pending_ = false;
    lock.unlock();
    try {
      connection_->Exec("PRAGMA wal_checkpoint(PASSIVE)");
    } catch (...) {
      // A failed checkpoint loses nothing (the frames stay in the WAL); the next one, or
      // the automatic backstop, moves them.
    }
    lock.lock();
  }
}

}  // namespace magcal::storage
