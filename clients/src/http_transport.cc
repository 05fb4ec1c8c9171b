#include "http_transport.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <thread>

#include "magcal/client/errors.h"
#include "magcal/common/digest.h"
#include "magcal/http/httplib.h"

namespace magcal::client::detail {
namespace {

constexpr std::size_t kProgressChunk = 64 * 1024;
constexpr auto kMaxRetryWait = std::chrono::milliseconds(10000);

// 409 with Retry-After: the same Idempotency-Key is still being processed
// (the first attempt's solve has not finished); asking again later is safe.
bool IsRetryable(const HttpResponse& response) {
  const int status = response.status;
  return status == 429 || status == 502 || status == 503 || status == 504 ||
         (status == 409 && !response.Header("Retry-After").empty());
}

// A Retry-After in delta-seconds (the form the service sends); HTTP dates are
// ignored in favour of our own backoff.
std::chrono::milliseconds RetryAfter(const HttpResponse& response,
                                     std::chrono::milliseconds fallback) {
  const std::string value = response.Header("Retry-After");
  int seconds = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), seconds);
  if (value.empty() || ec != std::errc() || end != value.data() + value.size() || seconds < 0) {
    return fallback;
  }
  return std::min(std::chrono::milliseconds(seconds * 1000), kMaxRetryWait);
}

std::string DescribeTransportError(httplib::Error error) {
  switch (error) {
    case httplib::Error::Connection:
      return "connection refused or host unreachable";
    case httplib::Error::ConnectionTimeout:
      return "timed out while connecting";
    case httplib::Error::Read:
      return "no answer in time (read timed out or connection closed)";
    case httplib::Error::Write:
      return "the connection broke while sending";
    case httplib::Error::SSLConnection:
    case httplib::Error::SSLServerVerification:
    case httplib::Error::SSLLoadingCerts:
      return "TLS handshake failed";
    default:
      return httplib::to_string(error);
  }
}

}  // namespace

bool CaseInsensitiveLess::operator()(const std::string& a, const std::string& b) const {
  return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(), [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) <
           std::tolower(static_cast<unsigned char>(y));
  });
}

std::string HttpResponse::Header(const std::string& name) const {
  const auto it = headers.find(name);
  return it == headers.end() ? std::string() : it->second;
}

HttpTransport::HttpTransport(ClientOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw ClientError(FailureKind::kBadInput, why);
}

HttpResponse HttpTransport::Send(const HttpRequest& request) const {
  httplib::Headers headers;
  for (const auto& [name, value] : request.headers) headers.emplace(name, value);
  if (!options_.api_key.empty()) headers.emplace("Authorization", "Bearer " + options_.api_key);
  headers.emplace("User-Agent", options_.user_agent);
  const std::string request_id = RandomHex(8);
  headers.emplace("X-Request-Id", request_id);

  const int attempts = request.safe_to_repeat ? options_.max_attempts : 1;
  std::chrono::milliseconds wait = options_.retry_backoff;
  std::string last_failure;
  for (int attempt = 1; attempt <= attempts; ++attempt) {
    httplib::Client http(options_.server_url);
    http.set_connection_timeout(options_.connect_timeout);
    http.set_read_timeout(options_.io_timeout);
    http.set_write_timeout(options_.io_timeout);
    http.set_keep_alive(false);
    // Bodies are compressed (or not) by the caller, on purpose: the
    // Idempotency-Key fingerprint is the body as sent.
    http.set_compress(false);
    http.set_decompress(true);

    httplib::Result result = [&]() {
      if (request.method == "GET") return http.Get(request.path, headers);
      if (!request.progress) {
        return http.Post(request.path, headers, request.body, request.content_type);
      }
      const std::string& body = request.body;
      const UploadProgress& progress = request.progress;
      return http.Post(
          request.path, headers, body.size(),
          [&body, &progress](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
            const std::size_t n = std::min(length, kProgressChunk);
            if (!sink.write(body.data() + offset, n)) return false;
            progress(offset + n, body.size());
            return true;
          },
          request.content_type);
    }();

    if (result) {
      HttpResponse response;
      response.status = result->status;
      for (const auto& [name, value] : result->headers) response.headers.emplace(name, value);
      response.body = std::move(result->body);
      response.attempts = attempt;
      response.request_id = request_id;
      if (attempt < attempts && IsRetryable(response)) {
        std::this_thread::sleep_for(RetryAfter(response, wait));
        wait *= 2;
        last_failure = "HTTP " + std::to_string(response.status);
        continue;
      }
      return response;
    }
    last_failure = DescribeTransportError(result.error());
    if (attempt < attempts) {
      std::this_thread::sleep_for(std::min(wait, kMaxRetryWait));
      wait *= 2;
    }
  }
  throw ClientError(FailureKind::kUnreachable,
                    "server " + options_.server_url + " unreachable: " + last_failure + " (" +
                        std::to_string(attempts) + (attempts == 1 ? " attempt)" : " attempts)"),
                    0, request_id);
}

std::string UrlEncode(const std::string& text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) != 0 || c == '-' || c == '.' || c == '_' || c == '~') {
      out.push_back(ch);
    } else {
      out.push_back('%');
      out.push_back(kHex[c >> 4U]);
      out.push_back(kHex[c & 0x0FU]);
    }
  }
  return out;
}

}  // namespace magcal::client::detail
