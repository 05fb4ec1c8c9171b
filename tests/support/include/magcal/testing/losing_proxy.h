#pragma once
// A loopback HTTP proxy that loses the first answer to a POST, for the clients' retry tests.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace magcal::testing {

/// A loopback proxy in front of a server that loses the first answer to a POST:
/// it forwards the request (the server makes the record), then holds the answer
/// back for `hold_first` — longer than the client waits — before passing it on.
/// Later POSTs pass straight through. Records each POST's Idempotency-Key.
class LosingProxy {
 public:
  LosingProxy(int upstream_port, std::chrono::milliseconds hold_first);
  ~LosingProxy();
  LosingProxy(const LosingProxy&) = delete;
  LosingProxy& operator=(const LosingProxy&) = delete;
  [[nodiscard]] int port() const;
  [[nodiscard]] int posts() const;
  /// The Idempotency-Key header of each POST, in arrival order ("" if none).
  [[nodiscard]] std::vector<std::string> keys() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace magcal::testing
