#pragma once
// Black-box test harness of the clients: run the real `magcal` and
// `magcal-server` binaries as child processes on loopback, in temporary
// directories, and capture what they print.

#include <sys/types.h>

#include <filesystem>
#include <map>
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
RunResult Run(const std::vector<std::string>& argv,
              const std::map<std::string, std::string>& env = {},
              const std::string& stdin_path = {}, double timeout_s = 120.0);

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

/// A loopback TCP port that nobody listens on (bound, then closed).
int ClosedLoopbackPort();

/// Whole file contents.
std::string ReadFile(const std::filesystem::path& path);
void WriteFile(const std::filesystem::path& path, const std::string& text);

}  // namespace magcal::testing
