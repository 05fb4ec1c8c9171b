#pragma once
// Child processes of the tests: started with posix_spawn, their output sent to files, every
// wait bounded (a hung child is killed, never waited on forever).

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace magcal::testing {

struct SpawnOptions {
  /// Set in the child's environment on top of ours; an empty value unsets the variable.
  std::map<std::string, std::string> env;
  std::filesystem::path stdin_path;   ///< empty: /dev/null
  std::filesystem::path stdout_path;  ///< empty: ours
  std::filesystem::path stderr_path;  ///< empty: ours; the same as stdout_path: one stream
  bool append = false;                ///< append to the output files instead of truncating
};

/// One running child. The destructor SIGKILLs and reaps a child still running.
class ChildProcess {
 public:
  /// Starts `argv` (argv[0] = the executable's path); throws std::runtime_error if it cannot.
  explicit ChildProcess(const std::vector<std::string>& argv, const SpawnOptions& options = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// The process id, or -1 once the child has been reaped.
  [[nodiscard]] pid_t pid() const { return pid_; }
  /// The exit status (128 + signal if killed) once it has exited (reaped); nullopt if running.
  std::optional<int> TryWait();
  /// Waits at most `timeout` for it to exit; nullopt if it still runs then.
  std::optional<int> WaitFor(std::chrono::milliseconds timeout);
  /// Waits at most `timeout`, then SIGKILLs it; returns the exit status (137 if killed).
  int WaitOrKill(std::chrono::milliseconds timeout);
  /// Sends `signal`, then WaitOrKill(`grace`). -1 if the child was already reaped.
  int Stop(int signal, std::chrono::milliseconds grace);

 private:
  pid_t pid_ = -1;
  int status_ = -1;
};

struct RunResult {
  int exit_code = -1;  ///< the exit status, or 128 + signal
  std::string out;     ///< stdout
  std::string err;     ///< stderr
  /// The lines of stderr (without line ends).
  [[nodiscard]] std::vector<std::string> ErrLines() const;
};

/// Runs `argv` to completion with extra environment variables and an optional stdin file,
/// capturing stdout and stderr; kills it after `timeout_s`.
RunResult RunProcess(const std::vector<std::string>& argv,
                     const std::map<std::string, std::string>& env = {},
                     const std::string& stdin_path = {}, double timeout_s = 120.0);

}  // namespace magcal::testing
