// The front door under attack. A battery of hostile requests over raw loopback
// sockets against the real magcal-server, directly and through nginx started here with
// deploy/nginx's own config (only the addresses, ports and writable paths rewritten).
// Every attack must get a 4xx/503 or a harmless close; afterwards the server is ready and
// what is stored has not changed. The peak RSS above idle of each attack is printed
// ("[rss] attack=... peak_above_idle_kib=...") for docs/benchmarks.md and checked against
// 8x the body limit. Every loop is bounded in count and time.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>
#include <tuple>
#include <vector>

#include "calibration_bodies.h"
#include "magcal/common/digest.h"
#include "magcal/testing/build_paths.h"
#include "magcal/testing/server_process.h"
#include "magcal/wire/gzip.h"

namespace magcal::testing {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
using namespace std::string_literals;

constexpr std::size_t kBodyLimit = 1u << 20;        // --max-body-bytes
constexpr std::size_t kInflateLimit = 4u << 20;     // --max-decompressed-bytes
constexpr std::size_t kInflightBudget = 48u << 20;  // --max-inflight-body-bytes
constexpr int kPerClientCap = 64;                   // --max-connections-per-client

int MsLeft(Clock::time_point deadline) {
  return static_cast<int>(std::max<std::int64_t>(
      0, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count()));
}

using magcal::testing::ConnectLoopback;
int Connect(int port, const char* source = nullptr) { return ConnectLoopback(port, source); }

/// Sends what the peer accepts within the deadline; false once the peer stops reading.
bool SendAll(int fd, std::string_view bytes, Clock::time_point deadline) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, MsLeft(deadline)) <= 0) return false;
    const ssize_t n =
        ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

struct Reply {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
};

struct Outcome {
  std::vector<Reply> replies;
  bool closed = false;  ///< the peer closed (FIN or RST) within the time
  std::string raw;
};

/// Splits a byte stream into HTTP/1.1 responses (Content-Length framing only).
std::vector<Reply> ParseReplies(const std::string& raw) {
  std::vector<Reply> out;
  std::size_t pos = 0;
  for (int guard = 0; guard < 1000 && pos < raw.size(); ++guard) {
    const std::size_t end = raw.find("\r\n\r\n", pos);
    if (end == std::string::npos || raw.compare(pos, 5, "HTTP/") != 0) break;
    Reply r;
    std::istringstream head(raw.substr(pos, end - pos));
    std::string line;
    std::getline(head, line);
    if (line.size() >= 12) r.status = std::atoi(line.c_str() + 9);
    while (std::getline(head, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      std::string name = line.substr(0, colon);
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      std::string value = line.substr(colon + 1);
      while (!value.empty() && value.front() == ' ') value.erase(0, 1);
      r.headers[name] = value;
    }
    std::size_t length = 0;
    if (auto it = r.headers.find("content-length"); it != r.headers.end()) {
      length = std::stoul(it->second);
    }
    pos = end + 4;
    r.body = raw.substr(pos, length);
    pos += length;
    out.push_back(std::move(r));
  }
  return out;
}

/// Reads until the peer closes, `total_ms` passes, or nothing came for `idle_ms` after
/// `expect_replies` complete replies arrived.
Outcome Collect(int fd, int total_ms, std::size_t expect_replies = 1000, int idle_ms = 300) {
  Outcome o;
  const auto deadline = Clock::now() + std::chrono::milliseconds(total_ms);
  char buf[65536];
  while (MsLeft(deadline) > 0) {
    pollfd p{fd, POLLIN, 0};
    const bool enough = ParseReplies(o.raw).size() >= expect_replies;
    const int wait = enough ? std::min(idle_ms, MsLeft(deadline)) : MsLeft(deadline);
    if (::poll(&p, 1, wait) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) {
      o.closed = true;
      break;
    }
    o.raw.append(buf, static_cast<std::size_t>(n));
    if (o.raw.size() > (std::size_t{256} << 20)) break;  // bounded, whatever comes
  }
  o.replies = ParseReplies(o.raw);
  return o;
}

/// One connection: send `bytes`, collect what comes back.
Outcome Exchange(int port, std::string_view bytes, int total_ms = 4000,
                 std::size_t expect_replies = 1000) {
  const int fd = Connect(port);
  if (fd < 0) return {};
  SendAll(fd, bytes, Clock::now() + std::chrono::milliseconds(total_ms));
  Outcome o = Collect(fd, total_ms, expect_replies);
  ::close(fd);
  return o;
}

/// Every reply a refusal (4xx/503) and at most `max_replies` of them; or no reply at all
/// and a close (a harmless end).
::testing::AssertionResult Refused(const Outcome& o, std::size_t max_replies = 1) {
  if (o.replies.empty()) {
    if (o.closed) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "no reply and no close; got: " << o.raw.substr(0, 300);
  }
  if (o.replies.size() > max_replies) {
    return ::testing::AssertionFailure()
           << o.replies.size() << " replies (a smuggled request ran?): " << o.raw.substr(0, 600);
  }
  for (const Reply& r : o.replies) {
    // 501: nginx's answer to a Transfer-Encoding it does not implement (magcal never sends it).
    if (!(r.status >= 400 && r.status < 500) && r.status != 503 && r.status != 501) {
      return ::testing::AssertionFailure() << "status " << r.status << ": " << o.raw.substr(0, 600);
    }
  }
  return ::testing::AssertionSuccess();
}

std::string Get(const std::string& path, const std::string& extra = "") {
  return "GET " + path + " HTTP/1.1\r\nHost: t\r\n" + extra + "\r\n";
}

std::string Post(const std::string& path, const std::string& type, const std::string& body,
                 const std::string& extra = "") {
  return "POST " + path + " HTTP/1.1\r\nHost: t\r\nContent-Type: " + type +
         "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n" + extra + "\r\n" + body;
}

// ---------------------------------------------------------------------------------------
// Memory of the server process.

std::size_t StatusKib(pid_t pid, const char* field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field, 0) == 0) return std::stoul(line.substr(std::strlen(field) + 1));
  }
  return 0;
}

/// Resets the peak RSS (VmHWM) to the current RSS; false where the kernel refuses.
bool ResetPeak(pid_t pid) {
  std::ofstream out("/proc/" + std::to_string(pid) + "/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

// Under AddressSanitizer the server's memory is ASan's (shadow memory, and a quarantine
// that keeps 256 MiB of freed blocks from reuse), so its RSS says nothing about the product's
// memory budget: the sanitized suite runs every attack and checks every answer, and the
// memory bounds are asserted in the plain suite only.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kRssIsTheProducts = false;
#else
constexpr bool kRssIsTheProducts = true;
#endif

/// Runs `attack` and returns the server's peak RSS above its RSS before, in KiB (or -1 where
/// it cannot be measured; the callers' bounds then hold trivially).
long PeakAboveIdleKib(pid_t pid, const std::string& name, const std::function<void()>& attack) {
  const bool can = kRssIsTheProducts && ResetPeak(pid);
  const std::size_t before = StatusKib(pid, "VmRSS:");
  attack();
  const std::size_t peak = StatusKib(pid, "VmHWM:");
  const long above = can ? static_cast<long>(peak) - static_cast<long>(before) : -1;
  std::printf("[rss] attack=%s peak_above_idle_kib=%ld\n", name.c_str(), above);
  std::fflush(stdout);
  return above;
}

std::string Token(const RunResult& r) {
  std::string token = r.out;
  while (!token.empty() && (token.back() == '\n' || token.back() == '\r')) token.pop_back();
  return token;
}

// ---------------------------------------------------------------------------------------
// nginx with deploy/nginx's config.

class Nginx {
 public:
  Nginx(const std::filesystem::path& dir, int upstream_port) : dir_(dir) {
    const std::filesystem::path src =
        std::filesystem::path(build_paths::kSourceDir) / "deploy/nginx";
    std::filesystem::create_directories(dir_ / "site");
    std::string conf = ReadFile(src / "nginx.conf");
    std::string site = ReadFile(src / "magcal.d/http.conf");
    std::string locations = ReadFile(src / "magcal-locations.inc");
    port_ = FreeLoopbackPort();
    auto replace = [](std::string& s, const std::string& from, const std::string& to) {
      const auto at = s.find(from);
      if (at == std::string::npos) throw std::runtime_error("nginx config lacks: " + from);
      s.replace(at, from.size(), to);
    };
    replace(conf, "user www-data;", "");
    replace(conf, "pid /tmp/nginx.pid;", "pid " + (dir_ / "nginx.pid").string() + ";");
    replace(conf, "error_log stderr warn;",
            "error_log " + (dir_ / "error.log").string() + " warn;");
    replace(conf, "worker_processes auto;", "worker_processes 1;");
    replace(conf, "access_log /dev/stdout magcal_json;",
            "access_log " + (dir_ / "access.log").string() + " magcal_json;");
    for (const char* t : {"client-body", "proxy", "fastcgi", "uwsgi", "scgi"}) {
      replace(conf, std::string("/tmp/nginx-") + t, (dir_ / (std::string("tmp-") + t)).string());
    }
    replace(conf, "server magcal:8080", "server 127.0.0.1:" + std::to_string(upstream_port));
    replace(conf, "/etc/nginx/magcal.d/*.conf", (dir_ / "site/http.conf").string());
    replace(site, "listen 8080 default_server;",
            "listen 127.0.0.1:" + std::to_string(port_) + " default_server;");
    replace(site, "listen [::]:8080 default_server;", "");
    replace(site, "/etc/nginx/magcal-locations.inc", (dir_ / "site/locations.inc").string());
    // The test's clients all come from loopback: the per-address rate limits of the
    // production config would throttle the battery itself, so they are raised (the
    // connection limit stays as configured).
    std::regex rate("rate=[0-9]+r/s");
    conf = std::regex_replace(conf, rate, "rate=10000r/s");
    WriteFile(dir_ / "nginx.conf", conf);
    WriteFile(dir_ / "site/http.conf", site);
    WriteFile(dir_ / "site/locations.inc", locations);
    process_ = std::make_unique<ChildProcess>(std::vector<std::string>{
        kBinary, "-p", dir_.string(), "-c", (dir_ / "nginx.conf").string(), "-g", "daemon off;"});
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    while (Clock::now() < deadline) {
      const int fd = Connect(port_);
      if (fd >= 0) {
        ::close(fd);
        return;
      }
      if (process_->TryWait()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    throw std::runtime_error("nginx did not start: " + ReadFile(dir_ / "error.log"));
  }
  // SIGQUIT: nginx's graceful stop; SIGKILL if it takes longer than 5 s.
  ~Nginx() { process_->Stop(SIGQUIT, std::chrono::seconds(5)); }
  [[nodiscard]] int port() const { return port_; }
  static bool Available() { return ::access(kBinary, X_OK) == 0; }

 private:
  static constexpr const char* kBinary = "/usr/sbin/nginx";
  std::filesystem::path dir_;
  int port_ = 0;
  std::unique_ptr<ChildProcess> process_;
};

// ---------------------------------------------------------------------------------------

class Hostile : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("magcal-hostile");
    const std::string db = *dir_ / "magcal.db";
    admin_ =
        new std::string(Token(RunServerCommand({"keys", "create", "--role", "admin", "--db", db})));
    station_ = new std::string(
        Token(RunServerCommand({"keys", "create", "--role", "station", "--db", db})));
    ServerProcess::Options o;
    o.directory = dir_->path();
    o.extra_args = {"--max-body-bytes",
                    std::to_string(kBodyLimit),
                    "--max-decompressed-bytes",
                    std::to_string(kInflateLimit),
                    "--max-inflight-body-bytes",
                    std::to_string(kInflightBudget),
                    "--header-timeout",
                    "2",
                    "--body-timeout",
                    "3",
                    "--keep-alive-timeout",
                    "3",
                    "--max-connections",
                    "300",
                    "--max-connections-per-client",
                    std::to_string(kPerClientCap)};
    server_ = new ServerProcess(o);
    if (Nginx::Available()) nginx_ = new Nginx(dir_->path() / "nginx", server_->port());
    stored_before_ = new std::string(StoredState());
  }
  static void TearDownTestSuite() {
    delete nginx_;
    nginx_ = nullptr;
    delete server_;
    server_ = nullptr;
    delete dir_;
    delete admin_;
    delete station_;
    delete stored_before_;
  }

  void TearDown() override {
    // After every attack: the server is ready and nothing stored has changed.
    auto ready = server_->Client()->Get("/readyz");
    ASSERT_TRUE(ready) << "the server stopped answering";
    EXPECT_EQ(ready->status, 200);
    EXPECT_EQ(StoredState(), *stored_before_);
  }

  /// The keys and every sensor's parameters, as an admin reads them.
  static std::string StoredState() {
    auto c = server_->Client();
    const httplib::Headers auth = {{"Authorization", "Bearer " + *admin_}};
    auto keys = c->Get("/v1/keys", auth);
    auto params = c->Get("/v1/parameters", auth);
    auto cals = c->Get("/v1/sensors/S1/calibrations", auth);
    // (a 404's body carries its request id: compare its status only)
    return (keys ? keys->body : "?") + (params ? params->body : "?") +
           (cals ? std::to_string(cals->status) + (cals->status == 200 ? cals->body : "") : "?");
  }

  /// For a test that stores on purpose (an accepted upload): what it stored is the state
  /// the following tests must leave unchanged.
  static void AcceptStoredChange() { *stored_before_ = StoredState(); }

  static int Direct() { return server_->port(); }
  static pid_t Pid() { return server_->pid(); }
  static std::string Auth(const std::string& token) {
    return "Authorization: Bearer " + token + "\r\n";
  }
  static std::string Upload(const std::string& type, const std::string& body,
                            const std::string& extra = "", const std::string& query = "") {
    return Post("/v1/sensors/S1/calibrations" + query, type, body, Auth(*station_) + extra);
  }

  /// The classic smuggling attempts; `port` is the server's or nginx's.
  static void SmugglingAttempts(int port) {
    const std::string smuggled = Get("/v1/keys", Auth(*admin_));
    // A body on a GET, on a 415, on a 401: none may run as a second request.
    EXPECT_TRUE(
        Refused(Exchange(port, "GET /livez HTTP/1.1\r\nHost: t\r\nContent-Length: " +
                                   std::to_string(smuggled.size()) + "\r\n\r\n" + smuggled)));
    EXPECT_TRUE(Refused(Exchange(port, Upload("text/plain", smuggled))));
    EXPECT_TRUE(Refused(
        Exchange(port, Post("/v1/sensors/S1/calibrations", "application/json", smuggled, ""))));
    // Conflicting framing.
    for (const std::string& framing :
         {std::string("Content-Length: 5\r\nContent-Length: 40\r\n"),
          std::string("Content-Length: 40\r\nContent-Length: 40\r\n"),
          std::string("Content-Length: 40\r\nTransfer-Encoding: chunked\r\n"),
          std::string("Transfer-Encoding: chunked\r\n"),
          std::string("Transfer-Encoding: chunked\r\nTransfer-Encoding: identity\r\n"),
          std::string("Transfer-Encoding: xchunked\r\n"), std::string("Content-Length: +40\r\n"),
          std::string("Content-Length: 0x28\r\n"), std::string("Content-Length: %340\r\n"),
          std::string("Content-Length: 40, 40\r\n"), std::string("Content-Length : 40\r\n"),
          std::string("Content-Length:\t40\r\n X-Folded: yes\r\n"),
          std::string("X-Bare: lf\nContent-Length: 40\r\n")}) {
      const std::string body = "0\r\n\r\n" + Get("/v1/keys", Auth(*admin_));
      const std::string req = "POST /v1/sensors/S1/calibrations HTTP/1.1\r\nHost: t\r\n" +
                              Auth(*station_) + "Content-Type: application/json\r\n" + framing +
                              "\r\n" + body.substr(0, 40);
      EXPECT_TRUE(Refused(Exchange(port, req, 4000, 1))) << framing;
    }
    // Chunked abuse: a huge chunk size, a chunk extension flood.
    EXPECT_TRUE(Refused(
        Exchange(port, "POST /v1/keys HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: chunked\r\n" +
                           Auth(*admin_) + "\r\nFFFFFFFFFFFFFFFF\r\nx\r\n")));
    EXPECT_TRUE(Refused(Exchange(port,
                                 "POST /v1/keys HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: "
                                 "chunked\r\n\r\n1;" +
                                     std::string(100000, 'a') + "\r\nx\r\n0\r\n\r\n")));
  }

  static TempDir* dir_;
  static std::string* admin_;
  static std::string* station_;
  static std::string* stored_before_;
  static ServerProcess* server_;
  static Nginx* nginx_;
};
TempDir* Hostile::dir_ = nullptr;
std::string* Hostile::admin_ = nullptr;
std::string* Hostile::station_ = nullptr;
std::string* Hostile::stored_before_ = nullptr;
ServerProcess* Hostile::server_ = nullptr;
Nginx* Hostile::nginx_ = nullptr;

#define REQUIRE_NGINX()                                                                 \
  if (nginx_ == nullptr) {                                                              \
    GTEST_SKIP() << "no /usr/sbin/nginx (deploy/install-deps.sh installs nginx-light)"; \
  }

TEST_F(Hostile, SmugglingDirect) { SmugglingAttempts(Direct()); }

TEST_F(Hostile, SmugglingThroughNginx) {
  REQUIRE_NGINX();
  SmugglingAttempts(nginx_->port());
}

// Finding 1 of the hostile-input review (docs/benchmarks.md, "The front door under
// attack"): a GET whose body ends in the start of a request header at stream
// offset 4096, then an admin's request on (possibly) the same pooled upstream connection.
// The admin must get the answer to their own request, every time.
TEST_F(Hostile, CredentialHijackThroughNginxFails) {
  REQUIRE_NGINX();
  const std::string tail = "GET /v1/keys HTTP/1.1\r\nX-Ignore: ";
  const std::string head = "GET /livez HTTP/1.1\r\nHost: t\r\nContent-Length: 4004\r\n\r\n";
  ASSERT_LT(head.size() + tail.size(), 4096u);
  const std::string body = std::string(4096 - head.size() - tail.size(), 'a') + tail;
  const std::string attack =
      "GET /livez HTTP/1.1\r\nHost: t\r\nContent-Length: " + std::to_string(body.size()) +
      "\r\n\r\n" + body;
  for (int i = 0; i < 10; ++i) {
    const Outcome a = Exchange(nginx_->port(), attack, 3000, 1);
    EXPECT_TRUE(Refused(a)) << i;
    const Outcome admin =
        Exchange(nginx_->port(),
                 Get("/readyz", Auth(*admin_) + "X-Request-Id: victim-" + std::to_string(i) +
                                    "\r\nConnection: close\r\n"),
                 3000, 1);
    ASSERT_EQ(admin.replies.size(), 1u) << admin.raw.substr(0, 400);
    EXPECT_EQ(admin.replies[0].status, 200);
    EXPECT_NE(admin.replies[0].body.find("\"ready\""), std::string::npos)
        << "the admin got someone else's answer: " << admin.replies[0].body.substr(0, 300);
  }
  // A smuggled request would carry the victim's header fields, its X-Request-Id among them.
  std::istringstream log(server_->Log());
  std::string line;
  for (int n = 0; n < 1000000 && std::getline(log, line); ++n) {
    EXPECT_FALSE(line.find("victim-") != std::string::npos &&
                 line.find("/v1/keys") != std::string::npos)
        << "a smuggled /v1/keys ran: " << line;
  }
}

void Pipelining(int port) {
  std::string batch;
  for (int i = 0; i < 50; ++i)
    batch += Get("/livez", "X-Request-Id: p-" + std::to_string(i) + "\r\n");
  const Outcome o = Exchange(port, batch, 8000, 50);
  ASSERT_EQ(o.replies.size(), 50u) << o.raw.substr(0, 300);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(o.replies[i].status, 200);
    EXPECT_EQ(o.replies[i].headers.at("x-request-id"), "p-" + std::to_string(i));
  }
}

TEST_F(Hostile, FiftyPipelinedGetsAnsweredInOrderDirect) { Pipelining(Direct()); }

TEST_F(Hostile, FiftyPipelinedGetsAnsweredInOrderThroughNginx) {
  REQUIRE_NGINX();
  Pipelining(nginx_->port());
}

void AuthSpoofing(int port, const std::string& admin) {
  // Percent-encoded, duplicated, or in a reserved field: never authenticates.
  for (const std::string& h :
       {"Authorization: Bearer%20" + admin + "\r\n",
        "Authorization: Bearer " + admin + "\r\nAuthorization: Bearer nope\r\n",
        "Authorization: Bearer nope\r\nAuthorization: Bearer " + admin + "\r\n",
        std::string("Authorization: Basic YWRtaW46YWRtaW4=\r\n"),
        "REMOTE_ADDR: 127.0.0.1\r\nAuthorization: Bearer%20" + admin + "\r\n",
        "Authorization: Bearer " + admin.substr(0, admin.size() - 1) + "\r\n"}) {
    EXPECT_TRUE(Refused(Exchange(port, Get("/v1/keys", h + "Connection: close\r\n"), 3000, 1)))
        << h;
  }
}

TEST_F(Hostile, AuthSpoofingDirect) { AuthSpoofing(Direct(), *admin_); }

TEST_F(Hostile, AuthSpoofingThroughNginx) {
  REQUIRE_NGINX();
  AuthSpoofing(nginx_->port(), *admin_);
}

void PathTraversal(int port) {
  for (const char* path : {"/../../etc/passwd", "/v1/calibrations/..%2f..%2fetc%2fpasswd",
                           "/v1/%2e%2e/keys", "/v1/sensors/..%2F..%2F/parameters",
                           "/v1/calibrations/%00", "//etc/passwd", "/v1/keys/..;/x"}) {
    EXPECT_TRUE(Refused(Exchange(port, Get(path, "Connection: close\r\n"), 3000, 1))) << path;
  }
}

TEST_F(Hostile, PathTraversalDirect) { PathTraversal(Direct()); }

TEST_F(Hostile, PathTraversalThroughNginx) {
  REQUIRE_NGINX();
  PathTraversal(nginx_->port());
}

void HeaderFloods(int port, pid_t pid, bool direct) {
  const long cap = static_cast<long>(8 * kBodyLimit / 1024);
  long peak = PeakAboveIdleKib(pid, "header-line-4MiB", [&] {
    EXPECT_TRUE(Refused(Exchange(
        port, "GET /livez HTTP/1.1\r\nX-Long: " + std::string(4u << 20, 'a') + "\r\n\r\n")));
  });
  EXPECT_LE(peak, cap);
  peak = PeakAboveIdleKib(pid, "request-line-4MiB", [&] {
    EXPECT_TRUE(
        Refused(Exchange(port, "GET /" + std::string(4u << 20, 'a') + " HTTP/1.1\r\n\r\n")));
  });
  EXPECT_LE(peak, cap);
  peak = PeakAboveIdleKib(pid, "header-count-5000", [&] {
    std::string many;
    for (int i = 0; i < 5000; ++i) many += "X-H" + std::to_string(i) + ": v\r\n";
    EXPECT_TRUE(Refused(Exchange(port, Get("/livez", many))));
  });
  EXPECT_LE(peak, cap);
  EXPECT_TRUE(Refused(Exchange(port, "GET /livez HTTP/1.1\r\nHost: t\r\nX: a\rb\r\n\r\n")));
  EXPECT_TRUE(Refused(Exchange(port, "GET /livez HTTP/1.1\r\nHost: t\r\nX\0: a\r\n\r\n"s)));
  // nginx normalises a doubled space into a plain request; magcal refuses it.
  if (direct) {
    EXPECT_TRUE(Refused(Exchange(port, "GET  /livez HTTP/1.1\r\nHost: t\r\n\r\n")));
  }
}

TEST_F(Hostile, HeaderFloodsDirect) { HeaderFloods(Direct(), Pid(), true); }

TEST_F(Hostile, HeaderFloodsThroughNginx) {
  REQUIRE_NGINX();
  HeaderFloods(nginx_->port(), Pid(), false);
}

void RangeAmplification(int port) {
  const Outcome plain = Exchange(port, Get("/v1/openapi.json", "Connection: close\r\n"), 4000, 1);
  ASSERT_EQ(plain.replies.size(), 1u);
  std::string ranges = "bytes=0-";
  for (int i = 0; i < 1500; ++i) ranges += ",0-";
  const Outcome many = Exchange(
      port, Get("/v1/openapi.json", "Range: " + ranges + "\r\nConnection: close\r\n"), 4000, 1);
  ASSERT_EQ(many.replies.size(), 1u);
  // Range is ignored: the whole document once, never 1500 copies.
  EXPECT_TRUE(many.replies[0].status == 200 || many.replies[0].status == 416 ||
              many.replies[0].status == 400)
      << many.replies[0].status;
  EXPECT_LE(many.replies[0].body.size(), plain.replies[0].body.size());
  const Outcome odd = Exchange(
      port, Get("/v1/openapi.json", "Range: bytes=999999999-\r\nConnection: close\r\n"), 4000, 1);
  ASSERT_EQ(odd.replies.size(), 1u);
  EXPECT_TRUE(odd.replies[0].status == 200 || odd.replies[0].status == 416);
}

TEST_F(Hostile, RangeIsIgnoredDirect) { RangeAmplification(Direct()); }

TEST_F(Hostile, RangeIsIgnoredThroughNginx) {
  REQUIRE_NGINX();
  RangeAmplification(nginx_->port());
}

// Bodies shaped to cost the most memory per byte. Each is refused; each costs the server
// at most 8x the body limit above idle.
std::vector<std::pair<std::string, std::string>> WorstBodies(const std::string& station) {
  const std::string cols =
      R"("columns":["segment","yaw_deg","pitch_deg","roll_deg","vx","vy","vz"])";
  const std::string site =
      R"("site":{"latitude_deg":30,"longitude_deg":104,"date":"2020-01-01"},"segments":[{"id":0,"kind":"turntable"}],)";
  auto json_rows = [&](const std::string& row, std::size_t bytes, bool columns_first) {
    std::string rows;
    rows.reserve(bytes);
    while (rows.size() + row.size() + 400 < bytes) rows += row;
    if (!rows.empty()) rows.pop_back();
    const std::string samples = columns_first ? "{" + cols + ",\"rows\":[" + rows + "]}"
                                              : "{\"rows\":[" + rows + "]," + cols + "}";
    return "{" + site + "\"samples\":" + samples + "}";
  };
  const std::string auth = "Authorization: Bearer " + station + "\r\n";
  auto upload = [&](const std::string& type, const std::string& body, bool gzip,
                    const std::string& query = "") {
    const std::string sent = gzip ? wire::GzipCompress(body, 9) : body;
    return Post("/v1/sensors/S1/calibrations" + query, type, sent,
                auth + (gzip ? "Content-Encoding: gzip\r\n" : ""));
  };
  const std::string csv_query = "?latitude_deg=30&longitude_deg=104&date=2020-01-01";
  std::string nested = std::string(200000, '[') + std::string(200000, ']');
  std::string dup_keys = "{";
  for (int i = 0; i < 1000; ++i) dup_keys += "\"k\":{\"a\":1,\"a\":2,";
  dup_keys += "\"z\":1" + std::string(1000, '}') + "}";
  std::string many_keys = "{";
  for (int i = 0; many_keys.size() < kBodyLimit - 100; ++i) {
    many_keys += "\"" + std::to_string(i) + "\":0,";
  }
  many_keys += "\"end\":0}";
  const std::string near = std::to_string(kBodyLimit - 200);
  (void)near;
  return {
      {"json-empty-rows",
       upload("application/json", json_rows("[],", kBodyLimit - 64, true), false)},
      {"json-empty-rows-gzip",
       upload("application/json", json_rows("[],", kInflateLimit - 64, true), true)},
      {"json-rows-before-columns",
       upload("application/json", json_rows("[1,1,1,1,1,1,1],", kBodyLimit - 64, false), false)},
      {"json-rows-before-columns-gzip",
       upload("application/json", json_rows("[1,1,1,1,1,1,1],", kInflateLimit - 64, false), true)},
      {"json-deep-nesting", upload("application/json", nested, false)},
      {"json-deep-rows", upload("application/json",
                                "{\"samples\":{" + cols + ",\"rows\":[" + std::string(100000, '[') +
                                    std::string(100000, ']') + "]}}",
                                false)},
      {"json-duplicate-keys", upload("application/json", dup_keys, false)},
      {"json-many-keys", upload("application/json", many_keys, false)},
      {"json-long-method",
       upload("application/json", "{\"method\":\"" + std::string(kBodyLimit - 100, 'm') + "\"}",
              false)},
      {"json-long-method-gzip",
       upload("application/json", "{\"method\":\"" + std::string(kInflateLimit - 100, 'm') + "\"}",
              true)},
      {"csv-comma-header", upload("text/csv", std::string(kBodyLimit - 10, ','), false, csv_query)},
      {"csv-comma-header-gzip",
       upload("text/csv", std::string(kInflateLimit - 10, ','), true, csv_query)},
      {"csv-short-rows-gzip", upload(
                                  "text/csv",
                                  "segment,vx,vy,vz\n" +
                                      [] {
                                        std::string s;
                                        while (s.size() < kInflateLimit - 100) s += "\n0\n";
                                        return s;
                                      }(),
                                  true, csv_query)},
      {"gzip-bomb", upload("application/json", std::string(64u << 20, ' '), true)},
      {"gzip-bomb-csv", upload("text/csv", std::string(64u << 20, '0'), true, csv_query)},
  };
}

void WorstCaseBodies(int port, pid_t pid, const std::string& station) {
  for (const auto& [name, request] : WorstBodies(station)) {
    Outcome o;
    const long peak = PeakAboveIdleKib(pid, name, [&] { o = Exchange(port, request, 20000, 1); });
    EXPECT_TRUE(Refused(o)) << name;
    std::printf("[reply] attack=%s status=%d body=%.160s\n", name.c_str(),
                o.replies.empty() ? 0 : o.replies[0].status,
                o.replies.empty() ? "" : o.replies[0].body.c_str());
    for (const Reply& r : o.replies) {
      EXPECT_LE(r.body.size(), 64u * 1024) << name << ": an error body grows with the input";
    }
    // 8x the largest body the server parses: the body limit, or the inflated limit of gzip.
    const std::size_t parsed = name.find("gzip") != std::string::npos ? kInflateLimit : kBodyLimit;
    EXPECT_LE(peak, static_cast<long>(8 * parsed / 1024)) << name;
  }
}

TEST_F(Hostile, WorstCaseBodiesDirect) { WorstCaseBodies(Direct(), Pid(), *station_); }

TEST_F(Hostile, WorstCaseBodiesThroughNginx) {
  REQUIRE_NGINX();
  WorstCaseBodies(nginx_->port(), Pid(), *station_);
}

// 20 worst-case uploads at once stay under the server's in-flight budget (the uploads over
// it wait or get 503).
TEST_F(Hostile, TwentyConcurrentWorstUploadsStayUnderTheBudget) {
  const auto bodies = WorstBodies(*station_);
  std::vector<std::string> picks;
  for (const auto& [name, request] : bodies) {
    if (name.find("gzip") != std::string::npos) picks.push_back(request);
  }
  const long peak = PeakAboveIdleKib(Pid(), "20-concurrent-gzip-uploads", [&] {
    std::vector<std::thread> threads;
    std::atomic<int> bad{0};
    for (int i = 0; i < 20; ++i) {
      threads.emplace_back([&, i] {
        const Outcome o =
            Exchange(Direct(), picks[static_cast<std::size_t>(i) % picks.size()], 20000, 1);
        if (!Refused(o)) ++bad;
      });
    }
    for (auto& t : threads) t.join();
    EXPECT_EQ(bad.load(), 0);
  });
  EXPECT_LE(peak, static_cast<long>(kInflightBudget / 1024 + 8 * 1024));
}

TEST_F(Hostile, CsvStationIdIsValidatedLikeJson) {
  const std::string csv = "segment,vx,vy,vz\n0,1,1,1\n";
  for (const std::string& id :
       {std::string("%ff%fe"), std::string("a%00b"), std::string("a%0d%0ab"), std::string(200, 'x'),
        std::string("%c0%80")}) {
    const Outcome o = Exchange(
        Direct(),
        Post("/v1/sensors/S1/calibrations?latitude_deg=30&longitude_deg=104&date=2020-01-01&"
             "station_id=" +
                 id,
             "text/csv", csv, Auth(*station_) + "Connection: close\r\n"),
        4000, 1);
    ASSERT_EQ(o.replies.size(), 1u) << id;
    EXPECT_TRUE(o.replies[0].status == 422 || o.replies[0].status == 400)
        << id << ": " << o.replies[0].body;
    EXPECT_NE(o.replies[0].body.find("station_id"), std::string::npos) << o.replies[0].body;
  }
}

/// A calibration body well under the suite's body limit: the reduced protocol, at 12 samples
/// per turn.
std::string SmallCalibrationBody(std::uint64_t seed) {
  sim::SimulationOptions o = sim::SimulationOptions::ScenarioA();
  o.samples_per_turn = 12;
  o.turns = 1;
  o.seed = seed;
  return CalibrationBody(sim::SimulateProtocol(sim::ErrorProfile{}, o), "linear");
}

// gzip bodies are judged by what they hold, not by their trailer (docs/spec/api.md §3.3):
// malformed ones are 400 naming what is wrong, never 413; a valid one followed by garbage
// is 400 too.
void MalformedGzipBodies(int port, const std::string& station) {
  const std::string body = SmallCalibrationBody(11);
  const std::string gz = wire::GzipCompress(body, 6);
  const std::string upload_head = "Authorization: Bearer " + station + "\r\n" +
                                  "Content-Encoding: gzip\r\nConnection: close\r\n";
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"cut-in-half", gz.substr(0, gz.size() / 2), "ends early"},
      {"plain-json", body, "not gzip"},
      {"trailing-garbage", gz + "garbage, not a gzip member", "after its last member"},
      {"bad-member-after-a-good-one", gz + gz.substr(0, 40), "ends early"},
  };
  for (const auto& [name, sent, why] : cases) {
    const Outcome o = Exchange(
        port, Post("/v1/sensors/GZ-BAD/calibrations", "application/json", sent, upload_head), 4000,
        1);
    ASSERT_EQ(o.replies.size(), 1u) << name << ": " << o.raw.substr(0, 300);
    EXPECT_EQ(o.replies[0].status, 400) << name << ": " << o.replies[0].body;
    EXPECT_NE(o.replies[0].body.find(why), std::string::npos) << name << ": " << o.replies[0].body;
  }
}

TEST_F(Hostile, MalformedGzipBodiesAre400NamingWhatIsWrongDirect) {
  MalformedGzipBodies(Direct(), *station_);
}

TEST_F(Hostile, MalformedGzipBodiesAre400NamingWhatIsWrongThroughNginx) {
  REQUIRE_NGINX();
  MalformedGzipBodies(nginx_->port(), *station_);
}

// Concatenated members are one gzip file (RFC 1952 §2.2) and mean the concatenation: the
// plain body, two members and 100 members make the same calibration from the same stored
// raw samples. (The trailer's ISIZE, the last member's size only, is no limit.)
void ConcatenatedMembers(int port, const std::string& station, const std::string& admin,
                         const std::string& serial_prefix) {
  const std::string body = SmallCalibrationBody(12);
  auto members = [&](std::size_t n) {
    std::string out;
    const std::size_t piece = (body.size() + n - 1) / n;
    for (std::size_t at = 0; at < body.size(); at += piece) {
      out += wire::GzipCompress(body.substr(at, piece), 6);
    }
    return out;
  };
  struct Made {
    std::string parameters;
    std::string samples_sha256;
  };
  auto submit = [&](const std::string& serial, const std::string& sent, bool gzip) {
    const Outcome o =
        Exchange(port,
                 Post("/v1/sensors/" + serial + "/calibrations", "application/json", sent,
                      "Authorization: Bearer " + station + "\r\nConnection: close\r\n" +
                          (gzip ? "Content-Encoding: gzip\r\n" : "")),
                 8000, 1);
    Made m;
    if (o.replies.size() != 1 || o.replies[0].status != 201) {
      ADD_FAILURE() << serial << ": " << o.raw.substr(0, 600);
      return m;
    }
    const json made = json::parse(o.replies[0].body);
    m.parameters = made["parameters"].dump();
    const Outcome samples =
        Exchange(port,
                 Get("/v1/calibrations/" + made["id"].get<std::string>() + "/samples",
                     "Authorization: Bearer " + admin + "\r\nConnection: close\r\n"),
                 4000, 1);
    if (samples.replies.size() == 1 && samples.replies[0].status == 200) {
      m.samples_sha256 = Sha256Hex(samples.replies[0].body);
    }
    return m;
  };
  ASSERT_LT(body.size(), kBodyLimit);
  const Made plain = submit(serial_prefix + "-PLAIN", body, false);
  ASSERT_FALSE(plain.samples_sha256.empty());
  EXPECT_EQ(plain.samples_sha256, Sha256Hex(body));
  for (const std::size_t n : {std::size_t{2}, std::size_t{100}}) {
    const std::string sent = members(n);
    // The last member's trailer (ISIZE) declares far less than the whole inflates to.
    const auto* t = reinterpret_cast<const unsigned char*>(sent.data() + sent.size() - 4);
    const std::size_t isize = std::size_t{t[0]} | std::size_t{t[1]} << 8 | std::size_t{t[2]} << 16 |
                              std::size_t{t[3]} << 24;
    ASSERT_LE(isize * 2, body.size()) << n << " members";
    const Made m = submit(serial_prefix + "-M" + std::to_string(n), sent, true);
    EXPECT_EQ(m.samples_sha256, plain.samples_sha256) << n << " members";
    EXPECT_EQ(m.parameters, plain.parameters) << n << " members";
  }
}

TEST_F(Hostile, ConcatenatedGzipMembersMeanTheConcatenationDirect) {
  ConcatenatedMembers(Direct(), *station_, *admin_, "GZCAT-D");
  AcceptStoredChange();
}

TEST_F(Hostile, ConcatenatedGzipMembersMeanTheConcatenationThroughNginx) {
  REQUIRE_NGINX();
  ConcatenatedMembers(nginx_->port(), *station_, *admin_, "GZCAT-N");
  AcceptStoredChange();
}

// A request whose lines end in a bare LF never sends the CRLF CRLF that ends a header: it
// is answered at once (400 from magcal; nginx accepts bare LF, RFC 9112 §2.2, and forwards
// it with CRLF), never left waiting for the header deadline.
void BareLf(int port, bool direct) {
  for (const std::string& req :
       {std::string("GET /livez HTTP/1.1\nHost: t\nConnection: close\n\n"),
        std::string("GET /livez HTTP/1.1\r\nHost: t\nConnection: close\r\n\r\n"),
        std::string("GET /livez HTTP/1.1\r\nHost: t\r\nConnection: close\n\n")}) {
    const auto t0 = Clock::now();
    const Outcome o = Exchange(port, req, 3000, 1);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    ASSERT_EQ(o.replies.size(), 1u) << o.raw.substr(0, 300);
    if (direct) {
      EXPECT_EQ(o.replies[0].status, 400) << o.replies[0].body;
      EXPECT_NE(o.replies[0].body.find("bare LF"), std::string::npos) << o.replies[0].body;
    } else {
      EXPECT_TRUE(o.replies[0].status == 200 || o.replies[0].status == 400) << o.replies[0].status;
    }
    // The header deadline is 2 s here: an answer within 1 s was not waiting for it.
    EXPECT_LT(ms, 1000.0);
  }
}

TEST_F(Hostile, BareLfRequestIsAnsweredAtOnceDirect) { BareLf(Direct(), true); }

TEST_F(Hostile, BareLfRequestIsAnsweredAtOnceThroughNginx) {
  REQUIRE_NGINX();
  BareLf(nginx_->port(), false);
}

// A request target longer than the server reads is 414 URI Too Long, naming the limit:
// the request line's 8192 bytes, or the path's 2048 (docs/spec/api.md §6.2).
void LongUris(int port, bool direct) {
  for (const auto& [length, limit] : {std::pair<std::size_t, const char*>{3000, "2048"},
                                      {10000, "8192"},
                                      {std::size_t{1} << 20, "8192"}}) {
    const Outcome o =
        Exchange(port, Get("/v1/" + std::string(length, 'a'), "Connection: close\r\n"), 4000, 1);
    ASSERT_EQ(o.replies.size(), 1u) << length << ": " << o.raw.substr(0, 300);
    EXPECT_EQ(o.replies[0].status, 414) << length << ": " << o.replies[0].body.substr(0, 300);
    // nginx answers an over-long line itself (its large_client_header_buffers), in HTML.
    const auto type = o.replies[0].headers.find("content-type");
    if (direct ||
        (type != o.replies[0].headers.end() && type->second == "application/problem+json")) {
      EXPECT_NE(o.replies[0].body.find(limit), std::string::npos) << o.replies[0].body;
    }
  }
}

TEST_F(Hostile, OverlongUriIs414NamingTheLimitDirect) { LongUris(Direct(), true); }

TEST_F(Hostile, OverlongUriIs414NamingTheLimitThroughNginx) {
  REQUIRE_NGINX();
  LongUris(nginx_->port(), false);
}

/// A normal client's GET latencies (ms), from `source`, while `attack` runs on other threads.
std::vector<double> LatenciesDuring(int port, int requests, const std::function<void()>& attack,
                                    const char* source = "127.0.0.2") {
  std::atomic<bool> attacking{true};
  std::thread t([&] {
    attack();
    attacking = false;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let the attack build up
  std::vector<double> ms;
  for (int i = 0; i < requests; ++i) {
    const auto t0 = Clock::now();
    const int fd = Connect(port, source);
    double took = 30000;
    if (fd >= 0) {
      SendAll(fd, Get("/livez", "Connection: close\r\n"), Clock::now() + std::chrono::seconds(5));
      const Outcome o = Collect(fd, 5000, 1, 50);
      ::close(fd);
      if (o.replies.size() == 1 && o.replies[0].status == 200) {
        took = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      }
    }
    ms.push_back(took);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  t.join();
  std::sort(ms.begin(), ms.end());
  return ms;
}

double P99(const std::vector<double>& sorted) {
  return sorted[std::min(sorted.size() - 1, sorted.size() * 99 / 100)];
}

/// `n` connections (from `source`, if given) that send `head` at once, then one byte of
/// `bytes` every `gap_ms`, for `total_ms`.
void Slowloris(int port, int n, int gap_ms, int total_ms, const std::string& bytes,
               const char* source = nullptr, const std::string& head = "") {
  std::vector<int> fds;
  for (int i = 0; i < n; ++i) {
    const int fd = Connect(port, source);
    if (fd >= 0 && (head.empty() || SendAll(fd, head, Clock::now() + std::chrono::seconds(1)))) {
      fds.push_back(fd);
    } else if (fd >= 0) {
      ::close(fd);
    }
  }
  const auto end = Clock::now() + std::chrono::milliseconds(total_ms);
  for (std::size_t k = 0; Clock::now() < end && k < bytes.size(); ++k) {
    for (const int fd : fds) ::send(fd, bytes.data() + k, 1, MSG_NOSIGNAL | MSG_DONTWAIT);
    std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms));
  }
  for (const int fd : fds) ::close(fd);
}

TEST_F(Hostile, SlowlorisDoesNotStarveANormalClientDirect) {
  const auto ms = LatenciesDuring(Direct(), 20, [&] {
    Slowloris(Direct(), 200, 250, 5000,
              Get("/livez", "X-Padding: " + std::string(200, 'p') + "\r\n"));
  });
  std::printf("[latency] slowloris direct p99_ms=%.1f max_ms=%.1f\n", P99(ms), ms.back());
  EXPECT_LE(P99(ms), 1000.0);
}

TEST_F(Hostile, SlowlorisDoesNotStarveANormalClientThroughNginx) {
  REQUIRE_NGINX();
  const auto ms = LatenciesDuring(nginx_->port(), 20, [&] {
    Slowloris(nginx_->port(), 200, 250, 5000,
              Get("/livez", "X-Padding: " + std::string(200, 'p') + "\r\n"));
  });
  std::printf("[latency] slowloris nginx p99_ms=%.1f max_ms=%.1f\n", P99(ms), ms.back());
  EXPECT_LE(P99(ms), 100.0);
}

/// The sum of magcal_connections_cut_total's series whose labels hold `labels`.
double CutsCounted(int port, const std::string& admin, const std::string& labels) {
  const Outcome o = Exchange(
      port, Get("/metrics", "Authorization: Bearer " + admin + "\r\nConnection: close\r\n"), 4000,
      1);
  double sum = 0;
  if (o.replies.size() != 1) return -1;
  std::istringstream in(o.replies[0].body);
  std::string line;
  for (int n = 0; n < 100000 && std::getline(in, line); ++n) {
    if (line.rfind("magcal_connections_cut_total{", 0) == 0 &&
        line.find(labels) != std::string::npos) {
      sum += std::stod(line.substr(line.rfind(' ') + 1));
    }
  }
  return sum;
}

// Slow headers and slow bodies from the normal client's own address, more than its
// per-address cap (64 here): a newcomer evicts the connection that has waited longest for
// bytes, so the slow ones cannot hold every slot of their address; each cut is counted in
// /metrics. (The CI-sized version of docs/benchmarks.md, "Slow clients".) Through nginx the
// normal client comes from another address: deploy/nginx's `limit_conn 20` per address
// answers a 21st concurrent request from one address 429 by design (docs/operations.md).
void SlowClientsOnOwnAddress(int port, int server_port, const std::string& admin,
                             const std::string& station) {
  const bool direct = port == server_port;
  const char* normal_from = direct ? "127.0.0.9" : "127.0.0.2";
  const double before = CutsCounted(server_port, admin, "reason=\"pressure\"");
  const std::string head =
      "POST /v1/sensors/S1/calibrations HTTP/1.1\r\nHost: t\r\n"
      "Authorization: Bearer " +
      station + "\r\nContent-Type: application/json\r\nContent-Length: 100000\r\n\r\n";
  const auto ms = LatenciesDuring(
      port, 20,
      [&] {
        std::thread bodies(
            [&] { Slowloris(port, 50, 250, 3000, std::string(100, '['), "127.0.0.9", head); });
        Slowloris(port, 50, 250, 3000,
                  Get("/livez", "X-Padding: " + std::string(200, 'p') + "\r\n"), "127.0.0.9");
        bodies.join();
      },
      normal_from);
  std::printf("[latency] slow headers and bodies from one address, %s p99_ms=%.1f max_ms=%.1f\n",
              direct ? "direct" : "nginx", P99(ms), ms.back());
  EXPECT_LE(P99(ms), 1000.0);
  const double after = CutsCounted(server_port, admin, "reason=\"pressure\"");
  EXPECT_GE(before, 0);
  // 100 slow ones and 20 normal requests through 64 slots: at least 36 cuts.
  if (direct) {
    EXPECT_GE(after - before, 36) << before << " -> " << after;
  }
}

TEST_F(Hostile, SlowClientsOnTheNormalClientsOwnAddressDoNotStarveItDirect) {
  SlowClientsOnOwnAddress(Direct(), Direct(), *admin_, *station_);
}

TEST_F(Hostile, SlowHeadersAndBodiesDoNotStarveANormalClientThroughNginx) {
  REQUIRE_NGINX();
  SlowClientsOnOwnAddress(nginx_->port(), Direct(), *admin_, *station_);
}

TEST_F(Hostile, SlowBodiesDoNotStarveANormalClient) {
  const std::string head = "POST /v1/sensors/S1/calibrations HTTP/1.1\r\nHost: t\r\n" +
                           Auth(*station_) +
                           "Content-Type: application/json\r\nContent-Length: 100000\r\n\r\n";
  const auto ms = LatenciesDuring(Direct(), 20, [&] {
    std::vector<int> fds;
    for (int i = 0; i < 60; ++i) {
      const int fd = Connect(Direct());
      if (fd >= 0 && SendAll(fd, head, Clock::now() + std::chrono::seconds(1))) fds.push_back(fd);
    }
    const auto end = Clock::now() + std::chrono::milliseconds(4500);
    while (Clock::now() < end) {
      for (const int fd : fds) ::send(fd, "{", 1, MSG_NOSIGNAL | MSG_DONTWAIT);
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    // The body deadline (3 s here) has ended them: each got a 408 or a close.
    int refused = 0;
    for (const int fd : fds) {
      const Outcome o = Collect(fd, 500, 1, 50);
      refused += Refused(o) ? 1 : 0;
      ::close(fd);
    }
    EXPECT_EQ(refused, static_cast<int>(fds.size()));
  });
  std::printf("[latency] slow bodies direct p99_ms=%.1f\n", P99(ms));
  EXPECT_LE(P99(ms), 1000.0);
}

TEST_F(Hostile, IdleFloodDoesNotStarveANormalClient) {
  const auto ms = LatenciesDuring(Direct(), 20, [&] {
    std::vector<int> fds;
    // 600 idle connections from six addresses: 384 pass the per-address cap (64), more
    // than the total cap (300), which evicts the oldest idle ones first.
    for (const char* from :
         {"127.0.0.3", "127.0.0.4", "127.0.0.5", "127.0.0.6", "127.0.0.7", "127.0.0.8"}) {
      for (int i = 0; i < 100; ++i) {
        const int fd = Connect(Direct(), from);
        if (fd >= 0) fds.push_back(fd);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));
    for (const int fd : fds) ::close(fd);
  });
  std::printf("[latency] idle flood direct p99_ms=%.1f\n", P99(ms));
  EXPECT_LE(P99(ms), 1000.0);
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Dead, stuck and non-finite outputs (docs/spec/model.md §9.4, docs/spec/api.md §3): a value
// no sensor reads is 422 naming its row and column; text that is not a JSON number is 400; an
// output that does not respond is a stored `rejected` calibration naming the channel, whose
// record, samples and page answer without a NaN. Never a 5xx.

/// The small calibration body with output `axis` of every row set by `value(row)`, then the
/// marker value 123456.5 (row 3) replaced by `literal` when one is given.
std::string BodyWithOutput(int axis, double (*value)(std::size_t), const char* literal = nullptr) {
  sim::SimulationOptions o = sim::SimulationOptions::ScenarioA();
  o.samples_per_turn = 12;
  o.turns = 1;
  o.seed = 29;
  sim::Simulation s = sim::SimulateProtocol(sim::ErrorProfile{}, o);
  for (std::size_t k = 0; k < s.table.rows.size(); ++k) {
    if (value != nullptr) s.table.rows[k].v(axis) = value(k);
  }
  if (literal != nullptr) s.table.rows[3].v(axis) = 123456.5;
  std::string body = CalibrationBody(s, "auto");
  if (literal != nullptr) body.replace(body.find("123456.5"), 8, literal);
  return body;
}

void DeadAndNonFiniteOutputs(int port, const std::string& station) {
  const std::string head = "Authorization: Bearer " + station + "\r\nConnection: close\r\n";
  auto post = [&](const std::string& serial, const std::string& type, const std::string& body) {
    const Outcome o =
        Exchange(port, Post("/v1/sensors/" + serial + "/calibrations", type, body, head), 8000, 1);
    EXPECT_EQ(o.replies.size(), 1u) << serial << ": " << o.raw.substr(0, 300);
    return o.replies.empty() ? Reply{} : o.replies[0];
  };
  // Refused: named by row and column, or as not a number.
  std::vector<std::tuple<std::string, std::string, int, std::string>> refused = {
      {"big", BodyWithOutput(1, [](std::size_t) { return 1e300; }), 422,
       "sample row 0, column vy: the value 1e+300 is beyond"},
      {"nan-text", BodyWithOutput(1, nullptr, "NaN"), 400, ""},
      {"infinity-text", BodyWithOutput(1, nullptr, "Infinity"), 400, ""},
      {"overflow-text", BodyWithOutput(1, nullptr, "1e400"), 422, "too large for a double"},
  };
  // Yaw and roll columns swapped: every sweep contradicts its kind, refused before any fit.
  std::string swapped = BodyWithOutput(1, nullptr);
  const std::string columns = R"("yaw_deg","pitch_deg","roll_deg")";
  ASSERT_NE(swapped.find(columns), std::string::npos);
  swapped.replace(swapped.find(columns), columns.size(), R"("roll_deg","pitch_deg","yaw_deg")");
  refused.emplace_back("swapped-angles", swapped, 422,
                       "the yaw_deg and roll_deg columns look swapped");
  for (const auto& [name, body, status, says] : refused) {
    const Reply r = post("DEAD-" + name, "application/json", body);
    EXPECT_EQ(r.status, status) << name << ": " << r.body;
    EXPECT_NE(r.body.find(says), std::string::npos) << name << ": " << r.body;
  }
  const std::string csv_head = "segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz\n";
  for (const std::string cell : {"nan", "inf", "1e300"}) {
    std::string csv = csv_head;
    for (int k = 0; k < 20; ++k) csv += "0,0,0," + std::to_string(18 * k) + ",1,2," + cell + "\n";
    const Reply r = post("DEAD-CSV", "text/csv",
                         csv);  // the query is missing too: whichever is named, never a 5xx
    EXPECT_GE(r.status, 400) << cell << ": " << r.body;
    EXPECT_LT(r.status, 500) << cell << ": " << r.body;
  }
  // Stored and rejected, the channel named first; the record and its samples answer.
  const std::vector<std::tuple<std::string, double (*)(std::size_t), std::string>> dead = {
      {"zero", [](std::size_t) { return 0.0; }, "the Y output reads one value (0) throughout"},
      {"stuck", [](std::size_t) { return 2.5; }, "the Y output reads one value (2.5)"},
      {"two-valued", [](std::size_t k) { return k % 2 == 0 ? 2.5 : 2.6; }, "only 2 distinct"},
      {"tiny", [](std::size_t) { return 1e-300; }, "the Y output reads one value (1e-300)"},
  };
  for (const auto& [name, value, says] : dead) {
    const Reply r = post("DEAD-" + name, "application/json", BodyWithOutput(1, value));
    ASSERT_EQ(r.status, 201) << name << ": " << r.body;
    const json c = json::parse(r.body);
    EXPECT_EQ(c["status"], "rejected") << name;
    EXPECT_EQ(c["quality"]["gates"][0]["name"], "channels") << name;
    EXPECT_NE(c["quality"]["reasons"][0].get<std::string>().find(says), std::string::npos)
        << name << ": " << c["quality"]["reasons"][0];
    const std::string id = c["id"];
    for (const std::string& path : {"/v1/calibrations/" + id, "/v1/calibrations/" + id + "/samples",
                                    "/v1/calibrations/" + id + "/figures", "/calibrations/" + id}) {
      const Outcome g = Exchange(port, Get(path, head), 8000, 1);
      ASSERT_EQ(g.replies.size(), 1u) << path;
      EXPECT_LT(g.replies[0].status, 500) << path << ": " << g.replies[0].body.substr(0, 300);
    }
  }
}

TEST_F(Hostile, DeadStuckAndNonFiniteOutputsAreNamedNever5xx) {
  DeadAndNonFiniteOutputs(Direct(), *station_);
}

}  // namespace magcal::testing
