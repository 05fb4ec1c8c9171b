#include "postgres_test_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <libpq-fe.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "magcal/common/digest.h"

namespace magcal::storage::testing {
namespace {

const std::string kBin = "/usr/lib/postgresql/15/bin/";
const std::string kInstallHint =
    "run deploy/install-deps.sh (it installs Debian's postgresql and libpq-dev packages)";

std::unique_ptr<PostgresTestServer>& Slot() {
  static std::unique_ptr<PostgresTestServer> server;
  return server;
}

// A TCP port on 127.0.0.1 that was free a moment ago.
int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("socket() failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(fd);
  if (port == 0) throw std::runtime_error("no free TCP port on 127.0.0.1");
  return port;
}

void Chown(const std::string& path, const passwd* user) {
  if (user != nullptr && ::chown(path.c_str(), user->pw_uid, user->pw_gid) != 0) {
    throw std::runtime_error("cannot chown " + path + " to the postgres user");
  }
}

}  // namespace

PostgresTestServer& PostgresTestServer::Instance() {
  auto& slot = Slot();
  if (!slot) slot.reset(new PostgresTestServer());
  return *slot;
}

void PostgresTestServer::Shutdown() { Slot().reset(); }

PostgresTestServer::PostgresTestServer() : password_(RandomHex(12)) {
  if (::access((kBin + "initdb").c_str(), X_OK) != 0 ||
      ::access((kBin + "pg_ctl").c_str(), X_OK) != 0) {
    throw std::runtime_error("the PostgreSQL 15 server binaries are missing (" + kBin +
                             "initdb, pg_ctl): " + kInstallHint);
  }
  if (::geteuid() == 0 && ::getpwnam("postgres") == nullptr) {
    throw std::runtime_error(
        "running as root, but there is no 'postgres' system user to run the test server as "
        "(initdb refuses root): " +
        kInstallHint);
  }
  std::string templ = (std::filesystem::temp_directory_path() / "magcal-pg-XXXXXX").string();
  if (::mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  dir_ = templ;
  try {
    InitDb();
    // The port was free when chosen; if another process took it since, choose again.
    for (int attempt = 1;; ++attempt) {
      port_ = FreeLoopbackPort();
      WriteConfig();
      try {
        Start();
        break;
      } catch (const std::exception&) {
        if (attempt == 3) throw;
      }
    }
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
    throw;
  }
}

PostgresTestServer::~PostgresTestServer() {
  if (running_)
    Run({kBin + "pg_ctl", "-D", dir_ + "/data", "-m", "immediate", "-w", "-t", "30", "stop"}, 40);
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

void PostgresTestServer::InitDb() {
  const passwd* user = ::geteuid() == 0 ? ::getpwnam("postgres") : nullptr;
  Chown(dir_, user);
  const std::string pwfile = dir_ + "/pwfile";
  std::ofstream(pwfile) << password_ << "\n";
  Chown(pwfile, user);
  const int rc = Run({kBin + "initdb", "-D", dir_ + "/data", "-U", "magcal", "--pwfile=" + pwfile,
                      "--auth-local=trust", "--auth-host=scram-sha-256", "-E", "UTF8",
                      "--locale=C.UTF-8", "--no-sync"},
                     120);
  std::filesystem::remove(pwfile);
  if (rc != 0)
    throw std::runtime_error("initdb failed (exit " + std::to_string(rc) + "):\n" + LogTail());
}

void PostgresTestServer::WriteConfig() {
  // Appended: for a setting given twice, the last line wins.
  std::ofstream conf(dir_ + "/data/postgresql.conf", std::ios::app);
  conf << "listen_addresses = '127.0.0.1'\n"
       << "port = " << port_ << "\n"
       << "unix_socket_directories = '" << dir_ << "'\n"
       << "max_connections = 60\nshared_buffers = 16MB\n";
}

void PostgresTestServer::Start() {
  const int rc = Run({kBin + "pg_ctl", "-D", dir_ + "/data", "-l", dir_ + "/server.log", "-w", "-t",
                      "60", "start"},
                     70);
  if (rc != 0) {
    throw std::runtime_error("pg_ctl start failed (exit " + std::to_string(rc) + ") on port " +
                             std::to_string(port_) + ":\n" + LogTail());
  }
  running_ = true;
}

void PostgresTestServer::Stop() {
  const int rc =
      Run({kBin + "pg_ctl", "-D", dir_ + "/data", "-m", "fast", "-w", "-t", "60", "stop"}, 70);
  if (rc != 0) throw std::runtime_error("pg_ctl stop failed:\n" + LogTail());
  running_ = false;
}

std::string PostgresTestServer::Conninfo(const std::string& dbname,
                                         const std::string* password) const {
  return "host=127.0.0.1 port=" + std::to_string(port_) + " dbname=" + dbname +
         " user=magcal password=" + (password != nullptr ? *password : password_) +
         " connect_timeout=5";
}

std::string PostgresTestServer::CreateDatabase() {
  const std::string name = "magcal_test_" + std::to_string(next_database_++);
  PGconn* c = PQconnectdb(Conninfo("postgres").c_str());
  std::string error;
  if (PQstatus(c) != CONNECTION_OK) {
    error = PQerrorMessage(c);
  } else {
    // A name this fixture made up (not input), so it may be part of the SQL text.
    PGresult* r = PQexec(c, ("CREATE DATABASE " + name).c_str());
    if (PQresultStatus(r) != PGRES_COMMAND_OK) error = PQresultErrorMessage(r);
    PQclear(r);
  }
  PQfinish(c);
  if (!error.empty()) throw std::runtime_error("cannot create database " + name + ": " + error);
  return Conninfo(name);
}

// Runs `args` (as the postgres user when root), its output appended to commands.log; kills
// it after `timeout_s`. Returns the exit status, or -1 if it had to be killed.
int PostgresTestServer::Run(const std::vector<std::string>& args, int timeout_s) const {
  std::vector<std::string> full;
  if (::geteuid() == 0) full = {"/usr/sbin/runuser", "-u", "postgres", "--"};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log = dir_ + "/commands.log";
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (out >= 0) {
      ::dup2(out, 1);
      ::dup2(out, 2);
    }
    if (in >= 0) ::dup2(in, 0);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string PostgresTestServer::LogTail() const {
  std::string text;
  for (const char* name : {"/commands.log", "/server.log"}) {
    std::ifstream in(dir_ + name);
    std::stringstream s;
    s << in.rdbuf();
    std::string t = s.str();
    if (t.size() > 2000) t = "..." + t.substr(t.size() - 2000);
    text += std::string(name + 1) + ":\n" + t + "\n";
  }
  return text;
}

}  // namespace magcal::storage::testing
