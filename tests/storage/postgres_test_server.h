#pragma once
// A private PostgreSQL 15 server for the tests of one test process: initdb in a fresh
// temporary directory, listening only on 127.0.0.1 on a free port (its Unix socket in that
// directory), stopped and removed when the process's tests end (PostgresEnvironment).
// Started on first use, so a process that runs only SQLite tests never starts one; each
// test gets a database of its own (CreateDatabase). As root (CI), initdb refuses to run,
// so the server runs as Debian's `postgres` system user (runuser), owning the directory.
//
// Missing server binaries are an error naming deploy/install-deps.sh, never a skip.
// Every command and wait is bounded in time.

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "magcal/testing/temp_dir.h"

namespace magcal::storage::testing {

class PostgresTestServer {
 public:
  /// The process's server, started on first use. Throws std::runtime_error saying what
  /// failed (with the tail of the server's log), or how to install PostgreSQL.
  static PostgresTestServer& Instance();
  /// Stops and removes the server if one was started.
  static void Shutdown();

  ~PostgresTestServer();
  PostgresTestServer(const PostgresTestServer&) = delete;
  PostgresTestServer& operator=(const PostgresTestServer&) = delete;

  /// A new empty database; returns its key=value connection string (with the password).
  std::string CreateDatabase();
  /// The connection string of database `dbname`, with `password` (default: the right one).
  [[nodiscard]] std::string Conninfo(const std::string& dbname,
                                     const std::string* password = nullptr) const;

  /// pg_ctl stop -m fast (clients are disconnected), and start again on the same port.
  void Stop();
  void Start();

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] const std::string& password() const { return password_; }

 private:
  PostgresTestServer();
  void InitDb();
  void WriteConfig();
  int Run(const std::vector<std::string>& args, int timeout_s) const;
  [[nodiscard]] std::string LogTail() const;

  [[nodiscard]] std::string Dir() const { return dir_->path().string(); }

  // The temporary directory: data/, server.log, commands.log. Removed after the destructor's
  // body has stopped the server, and by itself when the constructor throws.
  std::unique_ptr<magcal::testing::TempDir> dir_;
  std::string password_;
  int port_ = 0;
  int next_database_ = 1;
  bool running_ = false;
};

/// A test with a fresh database of its own on the process's server (`conninfo_`); a server
/// that cannot start fails the test with the reason.
class PostgresDatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      conninfo_ = PostgresTestServer::Instance().CreateDatabase();
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
  }
  std::string conninfo_;
};

/// Stops the server after the last test of the process (registered by the test's main file).
class PostgresEnvironment : public ::testing::Environment {
 public:
  void TearDown() override { PostgresTestServer::Shutdown(); }
};

}  // namespace magcal::storage::testing
