#include "magcal/api/http_server.h"

#include <charconv>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>

#include "call.h"
#include "connection.h"
#include "httplib_include.h"
#include "magcal/api/problem.h"
#include "magcal/common/digest.h"
#include "magcal/common/error.h"
#include "magcal/common/number_format.h"
#include "magcal/store/store.h"
#include "magcal/store/timestamp.h"

namespace magcal::api {

using detail::Call;
using detail::Permission;
using detail::RequestState;
using detail::Route;
using detail::Services;
using detail::StateOf;

bool ServerOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& text) {
    if (why != nullptr) *why = text;
    return false;
  };
  if (host.empty()) return fail("the listen host is empty");
  if (port < 0 || port > 65535) return fail("the listen port must be in 0..65535");
  if (threads < 1 || threads > 1024) return fail("--threads must be in 1..1024");
  if (max_body_bytes < 1024) return fail("--max-body-bytes must be at least 1024");
  if (max_decompressed_bytes < max_body_bytes) {
    return fail("--max-decompressed-bytes must be at least --max-body-bytes");
  }
  if (read_timeout_s < 1 || write_timeout_s < 1) return fail("timeouts must be at least 1 s");
  if (keep_alive_timeout_s < 1) return fail("the keep-alive timeout must be at least 1 s");
  if (keep_alive_max_count < 1) return fail("the keep-alive request count must be at least 1");
  if (header_timeout_s < 1 || body_timeout_s < 1) {
    return fail("the header and body timeouts must be at least 1 s");
  }
  if (max_header_bytes < 1024 || max_header_bytes > (std::size_t{1} << 20)) {
    return fail("--max-header-bytes must be in 1024..1048576");
  }
  if (max_header_count < 8) return fail("--max-header-count must be at least 8");
  if (max_connections < 1 || max_connections > 65536) {
    return fail("--max-connections must be in 1..65536");
  }
  if (max_connections_per_client < 1) {
    return fail("--max-connections-per-client must be at least 1");
  }
  if (max_inflight_body_bytes < max_body_bytes + 8 * max_decompressed_bytes) {
    return fail(
        "--max-inflight-body-bytes must hold at least one upload of the largest kind "
        "(--max-body-bytes + 8 x --max-decompressed-bytes)");
  }
  return true;
}

namespace detail {

namespace {
thread_local RequestState tls_state;
}  // namespace

RequestState& StateOf(const httplib::Request& req) {
  // cpp-httplib reuses the same stack slot for consecutive requests of a keep-alive
  // connection, so the address alone does not tell requests apart: the logger, which
  // runs last for every request, also ends the state (EndState).
  if (tls_state.request != &req) {
    tls_state = RequestState{};
    tls_state.request = &req;
    tls_state.start = std::chrono::steady_clock::now();
  }
  return tls_state;
}

void EndState() { tls_state.request = nullptr; }

void SendJson(httplib::Response& res, int status, std::string body, std::string_view content_type) {
  res.status = status;
  res.body = std::move(body);
  res.set_header("Content-Type", std::string(content_type));
}

}  // namespace detail

namespace {

bool IsTokenChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
         c == '_' || c == '.' || c == ':';
}

/// The client's X-Request-Id if it is a sane token (1..128 of [A-Za-z0-9._:-]), else a new one.
std::string RequestIdFor(const httplib::Request& req) {
  const std::string& given = req.get_header_value("X-Request-Id");
  if (!given.empty() && given.size() <= 128) {
    bool ok = true;
    for (char c : given) ok = ok && IsTokenChar(c);
    if (ok) return given;
  }
  return RandomHex(16);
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

bool MethodTakesBody(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH";
}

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

}  // namespace

struct HttpServer::Impl {
  ServerOptions options;
  ServiceDependencies deps;
  detail::Metrics metrics;
  std::atomic<bool> draining{false};
  std::atomic<bool> keys_seen{false};  // open mode has ended (see ServerOptions::open_mode)
  Services services;
  detail::GuardedServer server{options};
  std::vector<std::pair<std::regex, const Route*>> matchers;  // for 405
  std::mutex log_mutex;

  Impl(ServerOptions o, ServiceDependencies d) : options(std::move(o)), deps(std::move(d)) {
    services.options = &options;
    services.field_model = deps.field_model;
    services.store = deps.store;
    services.metrics = &metrics;
    services.draining = &draining;
    if (!deps.log) {
      deps.log = [this](std::string_view line) {
        std::lock_guard lock(log_mutex);
        std::fwrite(line.data(), 1, line.size(), stderr);
        std::fputc('\n', stderr);
        std::fflush(stderr);
      };
    }
    Install();
  }

  void WriteProblem(const httplib::Request& req, httplib::Response& res, RequestState& state,
                    std::exception_ptr error) {
    std::string internal;
    Problem p = ProblemFromException(error, &internal);
    if (p.status() >= 500) state.internal_error = internal;
    WriteProblem(req, res, state, p);
  }

  static void WriteProblem(const httplib::Request& req, httplib::Response& res, RequestState& state,
                           const Problem& p) {
    for (const auto& [name, value] : p.headers) res.set_header(name, value);
    detail::SendJson(res, p.status(), RenderProblem(p, req.path, state.id),
                     "application/problem+json");
  }

  // Open mode lasts only while no key exists; once one is seen it is over.
  bool KeysExist() {
    if (keys_seen.load(std::memory_order_acquire)) return true;
    const bool any = detail::TimedStore(services, "count_keys",
                                        [&] { return services.store->CountActiveApiKeys() > 0; });
    if (any) keys_seen.store(true, std::memory_order_release);
    return any;
  }

  void Authorize(Permission permission, const httplib::Request& req, RequestState& state) {
    if (permission == Permission::kPublic) return;
    if (options.open_mode && !KeysExist()) return;
    const std::string& header = req.get_header_value("Authorization");
    const std::vector<std::pair<std::string, std::string>> challenge = {
        {"WWW-Authenticate", "Bearer realm=\"magcal\""}};
    if (header.empty()) {
      throw HttpError(HttpFailure::kUnauthorized,
                      "This route needs an API key: send 'Authorization: Bearer <key>'.",
                      challenge);
    }
    if (header.size() < 7 || Lower(header.substr(0, 7)) != "bearer ") {
      throw HttpError(HttpFailure::kUnauthorized,
                      "The Authorization header must use the Bearer scheme.", challenge);
    }
    const std::string token = Trim(std::string_view(header).substr(7));
    auto key = detail::TimedStore(services, "authenticate",
                                  [&] { return services.store->Authenticate(token); });
    if (!key) {
      throw HttpError(HttpFailure::kUnauthorized, "The API key is unknown or revoked.", challenge);
    }
    state.key_id = key->id;
    const store::Role role = key->role;
    bool allowed = false;
    switch (permission) {
      case Permission::kPublic:
        allowed = true;
        break;
      case Permission::kRead:
        allowed = true;  // every role may read
        break;
      case Permission::kSubmit:
        allowed = role == store::Role::kStation;
        break;
      case Permission::kManageKeys:
        allowed = role == store::Role::kAdmin;
        break;
    }
    if (!allowed) {
      throw HttpError(HttpFailure::kForbidden,
                      "A key with role '" + std::string(store::WireName(role)) + "' may not " +
                          req.method + " " + state.route + ".");
    }
  }

  void Dispatch(const Route& route, const httplib::Request& req, httplib::Response& res,
                const httplib::ContentReader* reader) {
    RequestState& state = StateOf(req);
    state.route = route.path;
    Call call{req, res, reader, services, state};
    try {
      Authorize(route.permission, req, state);
      route.handler(call);
    } catch (...) {
      WriteProblem(req, res, state, std::current_exception());
      if (reader != nullptr && !call.body_consumed) CloseAfterResponse(req);
    }
  }

  void LogRequest(const httplib::Request& req, const httplib::Response& res) {
    RequestState& state = StateOf(req);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - state.start).count();
    metrics.ObserveRequest(state.route, req.method, res.status, seconds);
    std::string line;
    line.reserve(320);
    line += "{\"ts\":" + JsonString(store::FormatTimestamp(store::Now()));
    line += ",\"level\":\"" + std::string(res.status >= 500 ? "error" : "info") + "\"";
    line += ",\"msg\":\"request\",\"request_id\":" + JsonString(state.id);
    line += ",\"method\":" + JsonString(req.method);
    line += ",\"route\":" + JsonString(state.route);
    line += ",\"path\":" + JsonString(req.path);
    line += ",\"status\":" + std::to_string(res.status);
    line += ",\"latency_ms\":" + FormatFixed(seconds * 1e3, 3);
    line +=
        ",\"serial\":" + (state.serial.empty() ? std::string("null") : JsonString(state.serial));
    line += ",\"bytes_in\":" + std::to_string(state.body_bytes);
    line += ",\"bytes_out\":" + std::to_string(res.body.size());
    if (!state.key_id.empty()) line += ",\"key_id\":" + JsonString(state.key_id);
    line += ",\"remote\":" + JsonString(req.remote_addr);
    if (!state.internal_error.empty()) line += ",\"error\":" + JsonString(state.internal_error);
    line += "}";
    detail::EndState();
    deps.log(line);
  }

  /// After the header checks: the body is read whole into the connection's buffer, against
  /// the server-wide body budget and the body deadline, before the request takes one of the
  /// request slots — a slow or stalled upload holds memory it reserved and no handler.
  void Admit(const httplib::Request& req, detail::ConnStream& conn) {
    const std::size_t length =
        req.has_header("Content-Length")
            ? static_cast<std::size_t>(std::stoull(req.get_header_value("Content-Length")))
            : 0;
    const auto deadline = detail::Clock::now() + std::chrono::seconds(options.body_timeout_s);
    if (length > 0) {
      const bool gzip = Lower(Trim(req.get_header_value("Content-Encoding"))) == "gzip";
      auto reserve = [&](std::size_t bytes) {
        if (!server.body_budget().Acquire(bytes, deadline)) {
          throw HttpError(HttpFailure::kServiceUnavailable,
                          "The server is receiving too many request bodies; retry later.",
                          {{"Retry-After", "5"}});
        }
        conn.reserved_bytes += bytes;
      };
      reserve(length);  // the raw body in the connection's buffer
      conn.declared_body = length;
      if (!conn.PrefetchBody(length, deadline)) {
        throw HttpError(HttpFailure::kRequestTimeout,
                        "The request body did not arrive whole within " +
                            std::to_string(options.body_timeout_s) + " s.");
      }
      // What the handler holds: the decoded body and what parsing it costs, at most 8x
      // its size whatever its shape (the wire parsers' caps). A gzip body's decoded size
      // is the one its trailer declares (ISIZE); inflating past it is refused (ReadBody).
      std::size_t decoded = length;
      if (gzip) {
        const std::string_view raw = conn.Buffered(length);
        decoded = options.max_decompressed_bytes + 1;
        if (raw.size() >= 18) {
          const auto* t = reinterpret_cast<const unsigned char*>(raw.data() + raw.size() - 4);
          decoded = std::size_t{t[0]} | std::size_t{t[1]} << 8 | std::size_t{t[2]} << 16 |
                    std::size_t{t[3]} << 24;
        }
        if (decoded > options.max_decompressed_bytes) {
          throw HttpError(HttpFailure::kPayloadTooLarge,
                          "The gzip body declares " + std::to_string(decoded) +
                              " bytes inflated, over the limit of " +
                              std::to_string(options.max_decompressed_bytes) + " bytes.");
        }
        conn.inflate_cap = decoded;
      }
      reserve(8 * std::max<std::size_t>(decoded, 1));
    }
    if (!server.request_slots().Acquire(1, deadline)) {
      throw HttpError(HttpFailure::kServiceUnavailable, "The server is busy; retry later.",
                      {{"Retry-After", "5"}});
    }
    conn.holds_slot = true;
    conn.write_deadline = detail::Clock::now() + std::chrono::seconds(6 * options.write_timeout_s);
  }

  void Install() {
    // One thread per open connection (bounded by max_connections, plus room for the
    // threads that answer 503 to connections over a cap); request slots bound the handlers.
    server.new_task_queue = [n = options.max_connections] {
      return new detail::ConnectionThreads(n + 64);
    };
    server.render_problem = [](int status, const std::string& why) {
      return RenderProblem(ProblemForStatus(status, why), "", RandomHex(16));
    };
    server.log_refusal = [this](int status, const std::string& client, const std::string& why) {
      deps.log("{\"ts\":" + JsonString(store::FormatTimestamp(store::Now())) +
               ",\"level\":\"info\",\"msg\":\"connection refused\",\"status\":" +
               std::to_string(status) + ",\"remote\":" + JsonString(client) +
               ",\"why\":" + JsonString(why) + "}");
    };
    server.set_read_timeout(options.read_timeout_s, 0);
    server.set_write_timeout(options.write_timeout_s, 0);
    server.set_keep_alive_timeout(options.keep_alive_timeout_s);
    server.set_keep_alive_max_count(static_cast<std::size_t>(options.keep_alive_max_count));
    // httplib writes the status line and headers, then the body, in separate
    // writes: with Nagle's algorithm on, a keep-alive client's delayed ACK holds
    // the body back ~40 ms on every answer (measured: 44 ms p50 for GET parameters).
    server.set_tcp_nodelay(true);
    // A second line of defence: the pre-routing guard refuses larger bodies before this.
    server.set_payload_max_length(options.max_body_bytes);

    server.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      detail::EndState();  // the first hook of a routed request: start afresh
      detail::ConnStream* conn = detail::CurrentConnection();
      if (conn != nullptr) conn->reached_routing = true;
      AdoptRawHeaders(req);
      RequestState& state = StateOf(req);
      state.id = RequestIdFor(req);
      try {
        if (req.path.size() > 2048) {
          throw Error(ErrorKind::kInvalidArgument, "The request path is too long.");
        }
        GuardRequestHeaders(req, options);
        // Range is ignored (RFC 9110 14.2 allows it): no route serves parts, and
        // cpp-httplib would answer any number of overlapping ranges (amplification).
        auto& mutable_req = const_cast<httplib::Request&>(req);
        mutable_req.ranges.clear();
        mutable_req.headers.erase("Range");
        if (conn != nullptr) Admit(req, *conn);
      } catch (...) {
        WriteProblem(req, res, state, std::current_exception());
        CloseAfterResponse(req);
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });

    // "Expect: 100-continue" is answered before routing; refuse a body we will not read
    // there, so the client does not send it at all.
    server.set_expect_100_continue_handler(
        [this](const httplib::Request& req, httplib::Response& res) {
          AdoptRawHeaders(req);
          RequestState& state = StateOf(req);
          state.id = RequestIdFor(req);
          try {
            GuardRequestHeaders(req, options);
          } catch (...) {
            WriteProblem(req, res, state, std::current_exception());
            CloseAfterResponse(req);
            return res.status;
          }
          return 100;
        });

    // Fills a problem body into answers cpp-httplib makes itself (404 of an unknown path,
    // 400 of an unparsable request, 413, 414) and turns a 404 of a known path into 405.
    server.set_error_handler(httplib::Server::HandlerWithResponse(
        [this](const httplib::Request& req, httplib::Response& res) {
          if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
          RequestState& state = StateOf(req);
          if (state.id.empty()) state.id = RequestIdFor(req);
          Problem p = ProblemForStatus(res.status, "");
          if (res.status == 404) {
            std::string allow;
            for (const auto& [re, route] : matchers) {
              if (std::regex_match(req.path, re)) {
                if (!allow.empty()) allow += ", ";
                allow += route->method;
              }
            }
            if (!allow.empty()) {
              p = ProblemForStatus(
                  405, req.method + " is not allowed on " + req.path + "; allowed: " + allow + ".");
              p.headers.emplace_back("Allow", allow);
            } else {
              p.body.detail = "There is no route " + req.path + ".";
            }
          } else {
            p.body.detail = p.body.title + ".";
          }
          WriteProblem(req, res, state, p);
          return httplib::Server::HandlerResponse::Handled;
        }));

    // No exception text ever reaches a client: the route wrapper catches everything, and
    // this catches whatever escapes cpp-httplib's own code paths.
    server.set_exception_handler(
        [this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
          RequestState& state = StateOf(req);
          if (state.id.empty()) state.id = RequestIdFor(req);
          WriteProblem(req, res, state, ep);
        });

    server.set_post_routing_handler([](const httplib::Request& req, httplib::Response& res) {
      RequestState& state = StateOf(req);
      if (state.id.empty()) state.id = RequestIdFor(req);
      res.set_header("X-Request-Id", state.id);
    });

    server.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
      LogRequest(req, res);
    });

    for (const Route& route : detail::RouteTable()) {
      const std::string pattern =
          std::regex_replace(std::string(route.path), std::regex(R"(\{[a-z_]+\})"), "([^/]+)");
      matchers.emplace_back(std::regex(pattern), &route);
      const Route* r = &route;
      const std::string method = route.method;
      if (method == "GET") {
        server.Get(pattern, [this, r](const httplib::Request& req, httplib::Response& res) {
          Dispatch(*r, req, res, nullptr);
        });
      } else if (method == "POST") {
        server.Post(pattern, [this, r](const httplib::Request& req, httplib::Response& res,
                                       const httplib::ContentReader& reader) {
          Dispatch(*r, req, res, &reader);
        });
      } else if (method == "DELETE") {
        server.Delete(pattern, [this, r](const httplib::Request& req, httplib::Response& res) {
          Dispatch(*r, req, res, nullptr);
        });
      }
    }
  }
};

HttpServer::HttpServer(ServerOptions options, ServiceDependencies dependencies) {
  std::string why;
  if (!options.IsValid(&why)) throw Error(ErrorKind::kInvalidArgument, why);
  if (dependencies.field_model == nullptr) {
    throw Error(ErrorKind::kInternal, "HttpServer needs a FieldModel");
  }
  // Checked here once, so that no handler has to ask: every route but the probes reads or
  // writes the store, and /readyz reports its health.
  if (dependencies.store == nullptr) {
    throw std::invalid_argument(
        "HttpServer: ServiceDependencies::store is required, and it is a null pointer");
  }
  impl_ = std::make_unique<Impl>(std::move(options), std::move(dependencies));
}

HttpServer::~HttpServer() = default;

int HttpServer::Bind() {
  auto& o = impl_->options;
  int port = o.port;
  if (port == 0) {
    port = impl_->server.bind_to_any_port(o.host);
    if (port < 0) port = 0;
  } else if (!impl_->server.bind_to_port(o.host, port)) {
    port = 0;
  }
  if (port > 0) impl_->server.WidenBacklog(1024);
  if (port <= 0) {
    throw Error(ErrorKind::kUnavailable, "cannot listen on " + o.host + ":" +
                                             std::to_string(o.port) +
                                             " (address in use, not local, or not permitted)");
  }
  return port;
}

void HttpServer::Run() { impl_->server.listen_after_bind(); }

void HttpServer::BeginDrain() { impl_->draining = true; }

void HttpServer::Stop() {
  impl_->draining = true;
  impl_->server.stop();
}

bool HttpServer::IsRunning() const { return impl_->server.is_running(); }

std::vector<RouteInfo> HttpServer::Routes() {
  std::vector<RouteInfo> out;
  for (const Route& r : detail::RouteTable()) out.push_back({r.method, r.path});
  return out;
}

}  // namespace magcal::api
