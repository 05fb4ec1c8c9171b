#include "magcal/api/http_server.h"

#include <charconv>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>

#include "call.h"
#include "httplib_include.h"
#include "magcal/api/problem.h"
#include "magcal/common/digest.h"
#include "magcal/common/error.h"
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

/// cpp-httplib 0.11.4 decides keep-alive from the *request's* Connection header and offers no
/// way for a handler to close the connection. When we answer without reading the body (413,
/// 411, 401 before a POST body, …) the unread bytes would be parsed as the next request, so we
/// rewrite the request's header: write_response_core then sends "Connection: close" and
/// well-behaved clients close. The Request object is not const (cpp-httplib owns it mutably
/// and hands it to us as const&), so the cast is defined behaviour.
void CloseAfterResponse(const httplib::Request& req) {
  auto& headers = const_cast<httplib::Request&>(req).headers;
  headers.erase("Connection");
  headers.emplace("Connection", "close");
}

/// The hardening checks made on the headers, before any body byte is read.
void GuardRequestHeaders(const httplib::Request& req, const ServerOptions& options) {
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
    if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) {
      throw Error(ErrorKind::kInvalidArgument,
                  "Content-Length '" + text + "' is not a non-negative integer.");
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
  httplib::Server server;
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
    char latency[32];
    std::snprintf(latency, sizeof latency, "%.3f", seconds * 1e3);
    line += ",\"latency_ms\":";
    line += latency;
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

  void Install() {
    server.new_task_queue = [n = options.threads] {
      return new httplib::ThreadPool(static_cast<std::size_t>(n));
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
      RequestState& state = StateOf(req);
      state.id = RequestIdFor(req);
      try {
        if (req.path.size() > 2048) {
          throw Error(ErrorKind::kInvalidArgument, "The request path is too long.");
        }
        GuardRequestHeaders(req, options);
      } catch (...) {
        WriteProblem(req, res, state, std::current_exception());
        if (req.has_header("Content-Length") || req.has_header("Transfer-Encoding")) {
          CloseAfterResponse(req);
        }
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });

    // "Expect: 100-continue" is answered before routing; refuse a body we will not read
    // there, so the client does not send it at all.
    server.set_expect_100_continue_handler(
        [this](const httplib::Request& req, httplib::Response& res) {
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
