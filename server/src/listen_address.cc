#include "listen_address.h"

#include <arpa/inet.h>

#include <charconv>

#include "magcal/common/error.h"

namespace magcal::server {

ListenAddress ParseListenAddress(std::string_view text) {
  auto fail = [&]() -> ListenAddress {
    throw Error(ErrorKind::kInvalidArgument,
                "--listen must be HOST:PORT (e.g. 127.0.0.1:8080 or [::1]:8080), got '" +
                    std::string(text) + "'");
  };
  ListenAddress out;
  std::string_view port_text;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      return fail();
    }
    out.host = std::string(text.substr(1, close - 1));
    port_text = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string_view::npos) return fail();
    out.host = std::string(text.substr(0, colon));
    port_text = text.substr(colon + 1);
    if (out.host.find(':') != std::string::npos) return fail();  // IPv6 needs brackets
  }
  if (out.host.empty() || port_text.empty()) return fail();
  const auto [end, ec] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), out.port);
  if (ec != std::errc{} || end != port_text.data() + port_text.size() || out.port < 0 ||
      out.port > 65535) {
    return fail();
  }
  return out;
}

bool IsLoopback(std::string_view host) {
  if (host == "localhost") return true;
  const std::string h(host);
  in_addr v4{};
  if (inet_pton(AF_INET, h.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;
  }
  in6_addr v6{};
  if (inet_pton(AF_INET6, h.c_str(), &v6) == 1) {
    return IN6_IS_ADDR_LOOPBACK(&v6);
  }
  return false;
}

std::string FormatListenAddress(const ListenAddress& address) {
  if (address.host.find(':') != std::string::npos) {
    return "[" + address.host + "]:" + std::to_string(address.port);
  }
  return address.host + ":" + std::to_string(address.port);
}

}  // namespace magcal::server
