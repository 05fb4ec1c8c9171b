#pragma once
// Black-box harness: starts the real magcal-server binary on a free loopback port
// (--listen 127.0.0.1:0 --port-file …) with a fresh database in a temporary
// directory, and talks to it over HTTP. The binary's path is compiled in
// (MAGCAL_SERVER_BINARY); the geomagnetic models come from $MAGCAL_GEOMAG_DIR.

#include <sys/types.h>

#include <Eigen/Core>  // before httplib.h: its <resolv.h> defines a `_res` macro that breaks Eigen
// (keep this order)
#include <httplib.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace magcal::testing {

/// Runs `magcal-server <args...>` to completion; returns its exit status, captures stdout/stderr.
struct CommandResult {
  int exit_status = -1;
  std::string out;
  std::string err;
};
CommandResult RunServerCommand(const std::vector<std::string>& args);

class ServerProcess {
 public:
  struct Options {
    std::vector<std::string> extra_args;  ///< appended to the command line
    std::filesystem::path directory;      ///< working directory; a fresh temp dir if empty
    bool expect_start = true;             ///< false: the server is expected to exit instead
    /// `--db` target: a PostgreSQL connection string; empty: magcal.db in `directory`.
    std::string db;
  };

  ServerProcess();
  explicit ServerProcess(Options options);
  ~ServerProcess();  // SIGKILLs a server still running
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] const std::filesystem::path& directory() const { return directory_; }
  [[nodiscard]] std::filesystem::path db_path() const { return directory_ / "magcal.db"; }

  /// A new client for this server (keep-alive; 10 s timeouts).
  [[nodiscard]] std::unique_ptr<httplib::Client> Client() const;

  /// Sends SIGTERM and waits; returns the exit status (128+signal if killed).
  int Terminate();
  /// Waits for a server that exits by itself (e.g. refused to start); returns its status.
  int WaitForExit();
  /// Everything the server wrote to stderr so far (its JSON log).
  [[nodiscard]] std::string Log() const;

 private:
  void Start(const Options& options);

  pid_t pid_ = -1;
  int port_ = 0;
  bool owns_directory_ = false;
  std::filesystem::path directory_;
  std::filesystem::path log_path_;
};

/// Sends raw bytes on a fresh TCP connection to 127.0.0.1:port and returns what comes back
/// until the server closes or `timeout_ms` passes.
std::string RawExchange(int port, const std::string& bytes, int timeout_ms = 3000);

}  // namespace magcal::testing
