#pragma once
// The HTTP layer of the client library: one request/response exchange over
// httplib::Client with timeouts, retries (only when repeating is safe) and the
// mapping of transport failures to ClientError(kUnreachable). Private to
// clients/; the public API is magcal/client/client.h.

#include <cstddef>
#include <functional>
#include <map>
#include <string>

#include "magcal/client/options.h"

namespace magcal::client::detail {

/// Called while a request body is being sent: bytes sent so far, total.
using UploadProgress = std::function<void(std::size_t sent, std::size_t total)>;

/// Header names compare case-insensitively (RFC 9110).
struct CaseInsensitiveLess {
  bool operator()(const std::string& a, const std::string& b) const;
};
using HeaderMap = std::multimap<std::string, std::string, CaseInsensitiveLess>;

struct HttpRequest {
  std::string method = "GET";  ///< GET or POST
  std::string path;            ///< path and query, already encoded
  HeaderMap headers;           ///< extra headers (Authorization is added from the options)
  std::string body;            ///< POST body, sent as is (compress it before)
  std::string content_type;    ///< POST body type
  /// True when the request may be repeated (GET, or POST with an Idempotency-Key).
  bool safe_to_repeat = true;
  UploadProgress progress;  ///< optional, POST only
};

struct HttpResponse {
  int status = 0;
  HeaderMap headers;
  std::string body;
  int attempts = 0;        ///< how many times the request was sent
  std::string request_id;  ///< the X-Request-Id sent (and normally echoed)

  /// The first value of a header, or empty.
  [[nodiscard]] std::string Header(const std::string& name) const;
};

class HttpTransport {
 public:
  /// Throws ClientError(kBadInput) when options.IsValid() fails.
  explicit HttpTransport(ClientOptions options);

  /// Sends the request, retrying as ClientOptions describes. Returns any HTTP
  /// answer (also 4xx/5xx: the caller maps those); throws
  /// ClientError(kUnreachable) when no answer came after the last attempt.
  HttpResponse Send(const HttpRequest& request) const;

  [[nodiscard]] const ClientOptions& options() const { return options_; }

 private:
  ClientOptions options_;
};

/// Percent-encodes one query-string or path component (RFC 3986 unreserved kept).
std::string UrlEncode(const std::string& text);

}  // namespace magcal::client::detail
