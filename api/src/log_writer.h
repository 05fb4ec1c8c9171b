#pragma once
// The server's default log sink: one line per request, written to a file descriptor
// (stderr) by a thread of its own, in batches. Under load a request costs a copy into a
// buffer instead of a write(2) of its own; a line is on its way within milliseconds, and
// none is dropped: when 4 MiB wait unwritten, writers wait for the disk (backpressure).
// The destructor writes what is left.

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

namespace magcal::api::detail {

class LineWriter {
 public:
  static constexpr std::size_t kMaxPendingBytes = std::size_t{4} << 20;
  /// How long the writer waits for more lines before it sleeps until woken.
  static constexpr std::chrono::milliseconds kBatchWindow{2};

  explicit LineWriter(int fd);
  ~LineWriter();
  LineWriter(const LineWriter&) = delete;
  LineWriter& operator=(const LineWriter&) = delete;

  /// Queues `line` and a newline.
  void Write(std::string_view line);

 private:
  void Run();

  int fd_;
  std::mutex mu_;
  std::condition_variable ready_;    ///< lines are pending, or stop
  std::condition_variable drained_;  ///< room again under kMaxPendingBytes
  std::string pending_;
  bool writer_asleep_ = false;  ///< the writer waits to be woken (else it looks again soon)
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace magcal::api::detail
