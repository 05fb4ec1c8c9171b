#include "magcal/testing/process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <sstream>
#include <stdexcept>
#include <thread>

#include "magcal/testing/temp_dir.h"

extern char** environ;

namespace magcal::testing {
namespace {

int DecodeStatus(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Our environment with `env` laid over it (an empty value removes the variable).
std::vector<std::string> MergedEnvironment(const std::map<std::string, std::string>& env) {
  std::vector<std::string> merged;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry(*e);
    if (env.count(entry.substr(0, entry.find('='))) == 0) merged.push_back(entry);
  }
  for (const auto& [name, value] : env) {
    if (!value.empty()) merged.push_back(name + "=" + value);
  }
  return merged;
}

std::vector<char*> Pointers(std::vector<std::string>& strings) {
  std::vector<char*> pointers;
  for (std::string& s : strings) pointers.push_back(s.data());
  pointers.push_back(nullptr);
  return pointers;
}

void RedirectOutputs(posix_spawn_file_actions_t* actions, const SpawnOptions& options) {
  const int flags = O_WRONLY | O_CREAT | (options.append ? O_APPEND : O_TRUNC);
  if (!options.stdout_path.empty()) {
    posix_spawn_file_actions_addopen(actions, 1, options.stdout_path.c_str(), flags, 0644);
  }
  if (options.stderr_path.empty()) return;
  if (options.stderr_path == options.stdout_path) {
    posix_spawn_file_actions_adddup2(actions, 1, 2);
  } else {
    posix_spawn_file_actions_addopen(actions, 2, options.stderr_path.c_str(), flags, 0644);
  }
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const SpawnOptions& options) {
  if (argv.empty()) throw std::runtime_error("ChildProcess: no program");
  std::vector<std::string> env_strings = MergedEnvironment(options.env);
  std::vector<std::string> args = argv;
  std::vector<char*> envp = Pointers(env_strings);
  std::vector<char*> argp = Pointers(args);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(
      &actions, 0, options.stdin_path.empty() ? "/dev/null" : options.stdin_path.c_str(), O_RDONLY,
      0);
  RedirectOutputs(&actions, options);
  const int rc = posix_spawn(&pid_, argp[0], &actions, nullptr, argp.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    pid_ = -1;
    throw std::runtime_error("cannot start " + argv[0]);
  }
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
}

std::optional<int> ChildProcess::TryWait() {
  if (pid_ <= 0) return status_;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == 0) return std::nullopt;
  status_ = r == pid_ ? DecodeStatus(status) : -1;
  pid_ = -1;
  return status_;
}

std::optional<int> ChildProcess::WaitFor(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (auto status = TryWait()) return status;
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

int ChildProcess::WaitOrKill(std::chrono::milliseconds timeout) {
  if (auto status = WaitFor(timeout)) return *status;
  ::kill(pid_, SIGKILL);
  int status = 0;
  status_ = ::waitpid(pid_, &status, 0) == pid_ ? DecodeStatus(status) : -1;
  pid_ = -1;
  return status_;
}

int ChildProcess::Stop(int signal, std::chrono::milliseconds grace) {
  if (pid_ <= 0) return -1;
  ::kill(pid_, signal);
  return WaitOrKill(grace);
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
  const TempDir io("magcal-run");
  SpawnOptions options{env, stdin_path, io.path() / "stdout", io.path() / "stderr"};
  RunResult result;
  {
    ChildProcess child(argv, options);
    result.exit_code =
        child.WaitOrKill(std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000.0)));
  }
  result.out = ReadFile(io.path() / "stdout");
  result.err = ReadFile(io.path() / "stderr");
  return result;
}

}  // namespace magcal::testing
