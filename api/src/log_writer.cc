#include "log_writer.h"

#include <unistd.h>

#include <cerrno>

namespace magcal::api::detail {
namespace {

void WriteAll(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // a closed or full log: nothing better to do than go on serving
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

LineWriter::LineWriter(int fd) : fd_(fd), thread_([this] { Run(); }) {}

LineWriter::~LineWriter() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  ready_.notify_one();
  thread_.join();
}

void LineWriter::Write(std::string_view line) {
  std::unique_lock lock(mu_);
  drained_.wait(lock, [&] { return pending_.size() < kMaxPendingBytes || stop_; });
  pending_.append(line);
  pending_.push_back('\n');
  const bool wake = writer_asleep_;
  writer_asleep_ = false;
  lock.unlock();
  if (wake) ready_.notify_one();
}

void LineWriter::Run() {
  std::string batch;
  std::unique_lock lock(mu_);
  for (;;) {
    // Lines that come within a moment of the last batch join the next one without a
    // wake-up call (a futex syscall per line under load); only a writer that found
    // nothing for that long sleeps until woken.
    if (!ready_.wait_for(lock, kBatchWindow, [&] { return !pending_.empty() || stop_; })) {
      writer_asleep_ = true;
      ready_.wait(lock, [&] { return !pending_.empty() || stop_; });
    }
    if (pending_.empty() && stop_) return;
    batch.swap(pending_);
    lock.unlock();
    drained_.notify_all();
    WriteAll(fd_, batch);
    batch.clear();
    lock.lock();
  }
}

}  // namespace magcal::api::detail
