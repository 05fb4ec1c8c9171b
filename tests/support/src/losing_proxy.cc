#include "magcal/testing/losing_proxy.h"

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "magcal/testing/http.h"

namespace magcal::testing {

struct LosingProxy::Impl {
  int upstream_port = 0;
  std::chrono::milliseconds hold_first{0};
  httplib::Server server;
  std::thread thread;
  int port = 0;
  std::atomic<int> posts{0};
  mutable std::mutex mutex;
  std::vector<std::string> keys;

  void Forward(const httplib::Request& req, httplib::Response& res) {
    httplib::Client upstream("127.0.0.1", upstream_port);
    upstream.set_read_timeout(std::chrono::seconds(60));
    upstream.set_decompress(false);
    httplib::Headers headers;
    for (const auto& [k, v] : req.headers) {
      // httplib adds the pseudo-headers REMOTE_* and LOCAL_* to a received request,
      // and has already inflated a gzip body: forward neither them nor the encoding.
      if (k != "Content-Length" && k != "Host" && k != "Content-Encoding" && k != "REMOTE_ADDR" &&
          k != "REMOTE_PORT" && k != "LOCAL_ADDR" && k != "LOCAL_PORT") {
        headers.emplace(k, v);
      }
    }
    auto result = upstream.Post(req.path, headers, req.body, req.get_header_value("Content-Type"));
    const int n = ++posts;
    {
      const std::lock_guard<std::mutex> lock(mutex);
      keys.push_back(req.get_header_value("Idempotency-Key"));
    }
    if (!result) {
      res.status = 502;
      return;
    }
    if (n == 1) std::this_thread::sleep_for(hold_first);
    res.status = result->status;
    res.set_content(result->body, result->get_header_value("Content-Type"));
  }
};

LosingProxy::LosingProxy(int upstream_port, std::chrono::milliseconds hold_first)
    : impl_(std::make_unique<Impl>()) {
  impl_->upstream_port = upstream_port;
  impl_->hold_first = hold_first;
  Impl* impl = impl_.get();
  impl_->server.Post(".*", [impl](const httplib::Request& req, httplib::Response& res) {
    impl->Forward(req, res);
  });
  impl_->port = impl_->server.bind_to_any_port("127.0.0.1");
  if (impl_->port <= 0) throw std::runtime_error("LosingProxy: cannot bind a loopback port");
  impl_->thread = std::thread([impl] { impl->server.listen_after_bind(); });
  // Debian's cpp-httplib (0.11) has no wait_until_ready().
  while (!impl_->server.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

LosingProxy::~LosingProxy() {
  impl_->server.stop();
  impl_->thread.join();
}

int LosingProxy::port() const { return impl_->port; }
int LosingProxy::posts() const { return impl_->posts; }
std::vector<std::string> LosingProxy::keys() const {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->keys;
}

}  // namespace magcal::testing
