#include "postgres_test_server.h"

#include <libpq-fe.h>
#include <pwd.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "magcal/common/digest.h"
#include "magcal/testing/http.h"
#include "magcal/testing/process.h"

namespace magcal::storage::testing {
namespace {

const std::string kBin = "/usr/lib/postgresql/15/bin/";
const std::string kInstallHint =
    "run deploy/install-deps.sh (it installs Debian's postgresql and libpq-dev packages)";

std::unique_ptr<PostgresTestServer>& Slot() {
  static std::unique_ptr<PostgresTestServer> server;
  return server;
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
  dir_ = std::make_unique<magcal::testing::TempDir>("magcal-pg");
  InitDb();
  // The port was free when chosen; if another process took it since, choose again.
  for (int attempt = 1;; ++attempt) {
    port_ = magcal::testing::FreeLoopbackPort();
    WriteConfig();
    try {
      Start();
      break;
    } catch (const std::exception&) {
      if (attempt == 3) throw;
    }
  }
}

PostgresTestServer::~PostgresTestServer() {
  if (running_)
    Run({kBin + "pg_ctl", "-D", Dir() + "/data", "-m", "immediate", "-w", "-t", "30", "stop"}, 40);
}

void PostgresTestServer::InitDb() {
  const passwd* user = ::geteuid() == 0 ? ::getpwnam("postgres") : nullptr;
  Chown(Dir(), user);
  const std::string pwfile = Dir() + "/pwfile";
  std::ofstream(pwfile) << password_ << "\n";
  Chown(pwfile, user);
  const int rc = Run({kBin + "initdb", "-D", Dir() + "/data", "-U", "magcal", "--pwfile=" + pwfile,
                      "--auth-local=trust", "--auth-host=scram-sha-256", "-E", "UTF8",
                      "--locale=C.UTF-8", "--no-sync"},
                     120);
  std::filesystem::remove(pwfile);
  if (rc != 0)
    throw std::runtime_error("initdb failed (exit " + std::to_string(rc) + "):\n" + LogTail());
}

void PostgresTestServer::WriteConfig() {
  // Appended: for a setting given twice, the last line wins.
  std::ofstream conf(Dir() + "/data/postgresql.conf", std::ios::app);
  conf << "listen_addresses = '127.0.0.1'\n"
       << "port = " << port_ << "\n"
       << "unix_socket_directories = '" << Dir() << "'\n"
       << "max_connections = 60\nshared_buffers = 16MB\n";
}

void PostgresTestServer::Start() {
  const int rc = Run({kBin + "pg_ctl", "-D", Dir() + "/data", "-l", Dir() + "/server.log", "-w",
                      "-t", "60", "start"},
                     70);
  if (rc != 0) {
    throw std::runtime_error("pg_ctl start failed (exit " + std::to_string(rc) + ") on port " +
                             std::to_string(port_) + ":\n" + LogTail());
  }
  running_ = true;
}

void PostgresTestServer::Stop() {
  const int rc =
      Run({kBin + "pg_ctl", "-D", Dir() + "/data", "-m", "fast", "-w", "-t", "60", "stop"}, 70);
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
// it after `timeout_s`. Returns the exit status (137 if it had to be killed).
int PostgresTestServer::Run(const std::vector<std::string>& args, int timeout_s) const {
  std::vector<std::string> full;
  if (::geteuid() == 0) full = {"/usr/sbin/runuser", "-u", "postgres", "--"};
  full.insert(full.end(), args.begin(), args.end());
  magcal::testing::SpawnOptions options;
  options.stdout_path = options.stderr_path = Dir() + "/commands.log";
  options.append = true;
  magcal::testing::ChildProcess child(full, options);
  return child.WaitOrKill(std::chrono::seconds(timeout_s));
}

std::string PostgresTestServer::LogTail() const {
  std::string text;
  for (const char* name : {"/commands.log", "/server.log"}) {
    std::string t = magcal::testing::ReadFile(Dir() + name);
    if (t.size() > 2000) t = "..." + t.substr(t.size() - 2000);
    text += std::string(name + 1) + ":\n" + t + "\n";
  }
  return text;
}

}  // namespace magcal::storage::testing
