// The checks and small helpers of the HTTP front door that run before a request
// reaches its route (request_guard.h).

#include "request_guard.h"

#include <charconv>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>

#include "call.h"
#include "connection.h"
#include "magcal/api/problem.h"
#include "magcal/common/digest.h"
#include "magcal/common/error.h"
#include "magcal/common/number_format.h"

namespace magcal::api::detail::guard {

namespace {
bool IsTokenChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
         c == '_' || c == '.' || c == ':';
}
}  // namespace

/// The client's X-Request-Id if it is a sane token (1..128 of [A-Za-z0-9._:-]), else a new one.
std::string RequestIdFor(const httplib::Request& req) {
  const std::string& given = req.get_header_value("X-Request-Id");
  if (!given.empty() && given.size() <= 128) {
    bool ok = true;
    for (char c : given) ok = ok && IsTokenChar(c);
    if (ok) return given;
  }
  // 128 random bits per request without a trip to the kernel's CSPRNG each time (a request
  // id names a line in the log; it guards nothing): a per-thread generator seeded from it.
  thread_local std::mt19937_64 generator = [] {
    const std::string seed = RandomHex(32);
    std::seed_seq seq(seed.begin(), seed.end());
    return std::mt19937_64(seq);
  }();
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string id(32, '0');
  for (int half = 0; half < 2; ++half) {
    std::uint64_t bits = generator();
    for (int i = 0; i < 16; ++i, bits >>= 4)
      id[static_cast<std::size_t>(16 * half + i)] = kDigits[bits & 15];
  }
  return id;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

std::string Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

/// Ends the connection after this answer. cpp-httplib 0.11.4 decides its "Connection: close"
/// header from the *request's* Connection header, so that is rewritten (the Request object
/// is not const: cpp-httplib owns it mutably and hands it to us as const&, so the cast is
/// defined behaviour); the connection loop (connection.cc) then really closes the socket.
/// It would also close it by itself, because the body was not read to its end.
void CloseAfterResponse(const httplib::Request& req) {
  auto& headers = const_cast<httplib::Request&>(req).headers;
  headers.erase("Connection");
  headers.emplace("Connection", "close");
  if (detail::ConnStream* conn = detail::CurrentConnection()) conn->must_close = true;
}

/// Replaces cpp-httplib's header fields, whose values it percent-decodes
/// ("Authorization: Bearer%20…" would authenticate, "Content-Length: %31%30" would frame),
/// by the fields exactly as sent, which the connection layer kept.
void AdoptRawHeaders(const httplib::Request& req) {
  detail::ConnStream* conn = detail::CurrentConnection();
  if (conn == nullptr || conn->headers_adopted) return;
  auto& r = const_cast<httplib::Request&>(req);
  const std::string addr = r.get_header_value("REMOTE_ADDR");
  const std::string port = r.get_header_value("REMOTE_PORT");
  r.headers.clear();
  for (const auto& [name, value] : conn->Fields()) r.headers.emplace(name, value);
  r.headers.emplace("REMOTE_ADDR", addr);
  r.headers.emplace("REMOTE_PORT", port);
  conn->headers_adopted = true;
}

namespace {
bool MethodTakesBody(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH";
}
}  // namespace

/// The hardening checks made on the headers, before any body byte is read.
void GuardRequestHeaders(const httplib::Request& req, const ServerOptions& options) {
  // Framing fields sent twice are read differently by different parsers: refuse them, and
  // the fields whose meaning a second copy would change.
  for (const char* name : {"Content-Length", "Transfer-Encoding", "Content-Encoding",
                           "Authorization", "Host", "Expect", "Connection"}) {
    if (req.get_header_value_count(name) > 1) {
      throw Error(ErrorKind::kInvalidArgument,
                  std::string("The header field ") + name + " is sent more than once.");
    }
  }
  if (req.has_header("Transfer-Encoding") && req.has_header("Content-Length")) {
    throw Error(ErrorKind::kInvalidArgument,
                "Both Content-Length and Transfer-Encoding are sent; send a Content-Length only.");
  }
  if (req.has_header("Transfer-Encoding")) {
    throw HttpError(HttpFailure::kLengthRequired,
                    "Transfer-Encoding '" + req.get_header_value("Transfer-Encoding") +
                        "' is not accepted; send the body with a Content-Length.");
  }
  if (req.has_header("Content-Encoding")) {
    const std::string enc = Lower(Trim(req.get_header_value("Content-Encoding")));
    if (enc != "gzip" && enc != "identity") {
      throw HttpError(HttpFailure::kUnsupportedMediaType,
                      "Content-Encoding '" + req.get_header_value("Content-Encoding") +
                          "' is not supported; send the body uncompressed or as gzip.");
    }
  }
  if (req.has_header("Content-Length")) {
    const std::string& text = req.get_header_value("Content-Length");
    std::uint64_t length = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), length);
    if (text.empty() || text.size() > 19 || text.front() < '0' || text.front() > '9' ||
        ec != std::errc{} || end != text.data() + text.size()) {
      throw Error(ErrorKind::kInvalidArgument,
                  "Content-Length '" + text.substr(0, 32) + "' is not a non-negative integer.");
    }
    if (length > 0 && !MethodTakesBody(req.method)) {
      throw Error(ErrorKind::kInvalidArgument, "A " + req.method + " request takes no body.");
    }
    if (length > options.max_body_bytes) {
      throw HttpError(HttpFailure::kPayloadTooLarge,
                      "The body of " + std::to_string(length) + " bytes is over the limit of " +
                          std::to_string(options.max_body_bytes) + " bytes.");
    }
  } else if (req.method == "POST" || req.method == "PUT" || req.method == "PATCH") {
    throw HttpError(HttpFailure::kLengthRequired,
                    "A " + req.method + " request needs a Content-Length.");
  }
}

std::string JsonString(std::string_view s) {
  return nlohmann::json(std::string(s))
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace magcal::api::detail::guard
