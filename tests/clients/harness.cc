#include "harness.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace magcal::testing {
namespace {

int WaitFor(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000.0));
  int status = 0;
  while (true) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0) return -1;
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

pid_t Spawn(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
            const std::string& stdin_path, const std::string& out_path,
            const std::string& err_path) {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry(*e);
    const std::string name = entry.substr(0, entry.find('='));
    if (env.count(name) == 0) env_strings.push_back(entry);
  }
  for (const auto& [name, value] : env) {
    if (!value.empty()) env_strings.push_back(name + "=" + value);  // empty = unset
  }
  std::vector<char*> envp;
  for (std::string& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> args = argv;
  std::vector<char*> argp;
  for (std::string& s : args) argp.push_back(s.data());
  argp.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(
      &actions, 0, stdin_path.empty() ? "/dev/null" : stdin_path.c_str(), O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0600);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0600);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argp[0], &actions, nullptr, argp.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0]);
  return pid;
}

}  // namespace

TempDir::TempDir() {
  std::random_device rd;
  const auto base = std::filesystem::temp_directory_path();
  for (int i = 0; i < 100; ++i) {
    path_ = base / ("magcal-clients-test-" + std::to_string(rd()));
    if (std::filesystem::create_directory(path_)) return;
  }
  throw std::runtime_error("cannot create a temporary directory");
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::vector<std::string> RunResult::ErrLines() const {
  std::vector<std::string> lines;
  std::istringstream in(err);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

RunResult RunProcess(const std::vector<std::string>& argv,
                     const std::map<std::string, std::string>& env, const std::string& stdin_path,
                     double timeout_s) {
  const TempDir io;
  const std::string out_path = io / "stdout", err_path = io / "stderr";
  const pid_t pid = Spawn(argv, env, stdin_path, out_path, err_path);
  RunResult result;
  result.exit_code = WaitFor(pid, timeout_s);
  result.out = ReadFile(out_path);
  result.err = ReadFile(err_path);
  return result;
}

ServerProcess::ServerProcess(std::string binary, std::filesystem::path dir)
    : binary_(std::move(binary)), dir_(std::move(dir)) {
  const std::string port_file = (dir_ / "port").string();
  std::error_code ec;
  std::filesystem::remove(port_file, ec);
  pid_ = Spawn({binary_, "--listen", "127.0.0.1:0", "--db", db(), "--port-file", port_file}, {}, {},
               (dir_ / "server.out").string(), (dir_ / "server.err").string());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("magcal-server exited at start: " + ReadFile(dir_ / "server.err"));
    }
    if (port_ == 0 && std::filesystem::exists(port_file)) {
      try {
        port_ = std::stoi(ReadFile(port_file));
      } catch (const std::exception&) {
        port_ = 0;
      }
    }
    if (port_ != 0) {
      httplib::Client http("127.0.0.1", port_);
      http.set_connection_timeout(std::chrono::seconds(1));
      if (auto res = http.Get("/readyz"); res && res->status == 200) return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  Stop();
  throw std::runtime_error("magcal-server did not become ready in 30 s: " +
                           ReadFile(dir_ / "server.err"));
}

ServerProcess::~ServerProcess() { Stop(); }

void ServerProcess::Stop() {
  if (pid_ <= 0) return;
  kill(pid_, SIGTERM);
  if (WaitFor(pid_, 10.0) < 0) kill(pid_, SIGKILL);
  pid_ = -1;
}

int ClosedLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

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

RunResult Magcal(std::vector<std::string> args, std::map<std::string, std::string> env,
                 const std::string& stdin_path) {
  args.insert(args.begin(), MAGCAL_CLI_BIN);
  for (const char* name : {"MAGCAL_SERVER", "MAGCAL_KEY", "MAGCAL_CACHE_DIR"}) {
    env.emplace(name, "");
  }
  return RunProcess(args, env, stdin_path);
}

void ExpectOneErrorLine(const RunResult& r, const std::string& needle) {
  const auto lines = r.ErrLines();
  ASSERT_EQ(lines.size(), 1U) << r.err;
  EXPECT_TRUE(lines[0].starts_with("magcal: error: ")) << lines[0];
  EXPECT_NE(lines[0].find(needle), std::string::npos) << lines[0];
}

}  // namespace magcal::testing
