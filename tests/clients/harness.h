#pragma once
// Black-box test harness of the clients: run the real `magcal` and
// `magcal-server` binaries as child processes on loopback, in temporary
// directories, and capture what they print.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace magcal::testing {

/// A fresh directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::string operator/(const std::string& name) const {
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

struct RunResult {
  int exit_code = -1;  ///< the exit status, or 128 + signal
  std::string out;     ///< stdout
  std::string err;     ///< stderr
  /// The lines of stderr (without line ends).
  [[nodiscard]] std::vector<std::string> ErrLines() const;
};

/// Runs `argv` (argv[0] = the executable path) with extra environment
/// variables, optional stdin file; waits at most `timeout_s` (then kills it).
RunResult RunProcess(const std::vector<std::string>& argv,
                     const std::map<std::string, std::string>& env = {},
                     const std::string& stdin_path = {}, double timeout_s = 120.0);

/// Runs the `magcal` tool built with these tests with `args`; the caller's
/// MAGCAL_SERVER, MAGCAL_KEY and MAGCAL_CACHE_DIR never leak in (`env` may set them).
RunResult Magcal(std::vector<std::string> args, std::map<std::string, std::string> env = {},
                 const std::string& stdin_path = {});

/// GoogleTest expectations: exactly one line on stderr, "magcal: error: ..."
/// containing `needle`.
void ExpectOneErrorLine(const RunResult& r, const std::string& needle);

/// The real magcal-server on a free loopback port with a temporary database.
class ServerProcess {
 public:
  /// Starts `binary` with --listen 127.0.0.1:0 --db <dir>/magcal.db --port-file
  /// <dir>/port and waits (≤ 30 s) until /readyz answers 200.
  ServerProcess(std::string binary, std::filesystem::path dir);
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  /// Stops it (SIGTERM, then SIGKILL after 10 s) and waits for it.
  void Stop();
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  [[nodiscard]] std::string db() const { return (dir_ / "magcal.db").string(); }

 private:
  std::string binary_;
  std::filesystem::path dir_;
  pid_t pid_ = -1;
  int port_ = 0;
};

/// A loopback proxy in front of a server that loses the first answer to a POST:
/// it forwards the request (the server makes the record), then holds the answer
/// back for `hold_first` — longer than the client waits — before passing it on.
/// Later POSTs pass straight through. Records each POST's Idempotency-Key.
class LosingProxy {
 public:
  LosingProxy(int upstream_port, std::chrono::milliseconds hold_first);
  ~LosingProxy();
  LosingProxy(const LosingProxy&) = delete;
  LosingProxy& operator=(const LosingProxy&) = delete;
  [[nodiscard]] int port() const;
  [[nodiscard]] int posts() const;
  /// The Idempotency-Key header of each POST, in arrival order ("" if none).
  [[nodiscard]] std::vector<std::string> keys() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A loopback TCP port that nobody listens on (bound, then closed).
int ClosedLoopbackPort();

/// Whole file contents.
std::string ReadFile(const std::filesystem::path& path);
void WriteFile(const std::filesystem::path& path, const std::string& text);

}  // namespace magcal::testing
