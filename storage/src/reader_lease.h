#pragma once
// A reader connection borrowed from SqliteStore's pool for the length of one read.

#include "magcal/storage/sqlite_store.h"
#include "sqlite_connection.h"

namespace magcal::storage {

class SqliteStore::ReaderLease {
 public:
  explicit ReaderLease(SqliteStore& store) : store_(store) {
    if (store_.in_memory_) {
      // The in-memory database has a single connection (see sqlite_store.h): reads take
      // the writer's mutex.
      memory_lock_ = std::unique_lock<std::mutex>(store_.writer_mutex_);
      connection_ = store_.writer_.get();
      return;
    }
    std::unique_lock<std::mutex> lock(store_.pool_mutex_);
    store_.pool_cv_.wait(lock, [this] { return !store_.idle_readers_.empty(); });
    connection_ = store_.idle_readers_.back();
    store_.idle_readers_.pop_back();
  }
  ~ReaderLease() {
    if (store_.in_memory_) return;
    {
      std::lock_guard<std::mutex> lock(store_.pool_mutex_);
      store_.idle_readers_.push_back(connection_);
    }
    store_.pool_cv_.notify_one();
  }
  ReaderLease(const ReaderLease&) = delete;
  ReaderLease& operator=(const ReaderLease&) = delete;

  Connection& operator*() const { return *connection_; }
  Connection* operator->() const { return connection_; }

 private:
  SqliteStore& store_;
  std::unique_lock<std::mutex> memory_lock_;
  Connection* connection_ = nullptr;
};

}  // namespace magcal::storage
