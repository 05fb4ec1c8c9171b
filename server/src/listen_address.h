#pragma once
// "HOST:PORT" as given to --listen / MAGCAL_LISTEN.

#include <string>
#include <string_view>

namespace magcal::server {

struct ListenAddress {
  std::string host;  ///< "127.0.0.1", "0.0.0.0", "::1" (no brackets), "localhost"
  int port = 0;      ///< 0..65535; 0 binds a free port
};

/// Parses "HOST:PORT" or "[IPv6]:PORT". Throws magcal::Error(kInvalidArgument) with a sentence.
ListenAddress ParseListenAddress(std::string_view text);

/// True for 127.0.0.0/8, ::1 and "localhost": addresses only this machine can reach.
bool IsLoopback(std::string_view host);

/// "host:port", with brackets around an IPv6 host.
std::string FormatListenAddress(const ListenAddress& address);

}  // namespace magcal::server
