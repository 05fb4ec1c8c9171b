#pragma once
// HTTP and TCP helpers of the black-box tests: cpp-httplib clients on loopback, raw bytes on a
// socket, free ports.

#include <memory>
#include <string>

#include "magcal/http/httplib.h"

namespace magcal::testing {

/// A TCP port on 127.0.0.1 that nobody listens on: bound, read back, closed. Free a moment ago,
/// so a test may also start a server on it (and retry if someone took it since).
int FreeLoopbackPort();

/// A keep-alive client of 127.0.0.1:port (10 s to connect, 30 s to read or write).
std::unique_ptr<httplib::Client> LoopbackClient(int port);

/// A TCP connection to 127.0.0.1:port (its file descriptor, -1 when it fails), from the
/// loopback address `source` if given (another address stands apart from a per-address cap).
int ConnectLoopback(int port, const char* source = nullptr);

/// Sends raw bytes on a fresh TCP connection to 127.0.0.1:port and returns what comes back
/// until the server closes or `timeout_ms` passes.
std::string RawExchange(int port, const std::string& bytes, int timeout_ms = 3000);

}  // namespace magcal::testing
