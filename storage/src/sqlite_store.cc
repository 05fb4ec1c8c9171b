// SqliteStore: opening, migrating, the reader pool, backup and health.
// Calibrations are in sqlite_calibrations.cc, API keys in sqlite_api_keys.cc.

#include "magcal/storage/sqlite_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>

#include "magcal/storage/migrations.h"
#include "reader_lease.h"
#include "sqlite_checkpointer.h"
#include "sqlite_connection.h"
#include "store_rules.h"

namespace magcal::storage {
namespace {

constexpr int kOpenFlags =
    SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX |
    SQLITE_OPEN_URI;  // NOMUTEX: each connection is used by one thread at a time

bool IsMemoryPath(const std::string& path) { return path == ":memory:"; }

// Brings the database to LatestSchemaVersion(), one migration per transaction. Each step
// reads user_version inside BEGIN IMMEDIATE, so two processes opening the same new file
// cannot both apply a migration. Each step also increments the schema cookie (PRAGMA
// schema_version): a migration that rewrites sqlite_schema itself (0003_zstd_codec.sql,
// writable_schema) does not change it, and other connections to the file would go on with
// the old schema; after DDL, one more increment only makes them reload it once more.
void Migrate(Connection& c, const std::string& path) {
  const int latest = LatestSchemaVersion();
  for (;;) {
    Transaction tx(c, Transaction::Mode::kImmediate);
    const auto version = static_cast<int>(c.QueryInt("PRAGMA user_version"));
    if (version > latest || version < 0) {
      throw NewerSchemaError("'" + path + "'", version, latest);
    }
    if (version == latest) {
      tx.Commit();
      return;
    }
    const Migration& m = Migrations()[static_cast<std::size_t>(version)];
    try {
      c.Exec(std::string(m.sql).c_str());
      const std::int64_t cookie = c.QueryInt("PRAGMA schema_version");
      c.Exec(("PRAGMA schema_version = " + std::to_string(cookie + 1)).c_str());
      c.Exec(("PRAGMA user_version = " + std::to_string(m.version)).c_str());
    } catch (const store::StorageError& e) {
      throw store::StorageError(
          e.kind(), "migration " + std::string(m.name) + " of '" + path + "' failed: " + e.what(),
          e.backend_code());
    }
    tx.Commit();
  }
}

void FsyncPath(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

bool SqliteStoreOptions::IsValid(std::string* why) const {
  std::string problem;
  if (path.empty()) {
    problem = "the database path is empty; give a file path or \":memory:\"";
  } else if (reader_connections < 1 || reader_connections > 64) {
    problem =
        "reader_connections must be between 1 and 64, not " + std::to_string(reader_connections);
  } else if (busy_timeout_ms < 0) {
    problem = "busy_timeout_ms must not be negative";
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

SqliteStore::SqliteStore(SqliteStoreOptions options)
    : options_(std::move(options)), in_memory_(IsMemoryPath(options_.path)) {}

SqliteStore::~SqliteStore() = default;

std::unique_ptr<SqliteStore> SqliteStore::Open(const SqliteStoreOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error(ErrorKind::kInvalidArgument, why);
  std::unique_ptr<SqliteStore> s(new SqliteStore(options));
  s->writer_ = std::make_unique<Connection>(options.path, kOpenFlags, options.busy_timeout_ms);
  Connection& w = *s->writer_;
  if (!s->in_memory_) {
    // WAL: readers never block the writer nor each other; the setting is persistent.
    if (w.QueryText("PRAGMA journal_mode = WAL") != "wal") {
      throw store::StorageError(ErrorKind::kUnavailable,
                                "the database '" + options.path +
                                    "' cannot use write-ahead logging (is it on a network or "
                                    "read-only file system?)",
                                0);
    }
    // After a 25 MB calibration the WAL file would otherwise stay that large.
    w.Exec("PRAGMA journal_size_limit = 67108864");
    // Checkpoints are WalCheckpointer's, after each calibration; the automatic one (in the
    // committing request, every 1000 pages by default) only as a backstop at 64 MiB.
    w.Exec("PRAGMA wal_autocheckpoint = 16384");
  }
  Migrate(w, options.path);
  if (!s->in_memory_) {
    for (int i = 0; i < options.reader_connections; ++i) {
      auto reader = std::make_unique<Connection>(options.path, kOpenFlags, options.busy_timeout_ms);
      reader->Exec("PRAGMA query_only = ON");
      s->idle_readers_.push_back(reader.get());
      s->readers_.push_back(std::move(reader));
    }
  }
  if (!s->in_memory_) {
    s->checkpointer_ =
        std::make_unique<WalCheckpointer>(options.path, kOpenFlags, options.busy_timeout_ms);
  }
  return s;
}

int SqliteStore::SchemaVersion() {
  ReaderLease c(*this);
  return static_cast<int>(c->QueryInt("PRAGMA user_version"));
}

std::string SqliteStore::IntegrityCheck() {
  ReaderLease c(*this);
  Statement st = c->Prepare("PRAGMA integrity_check");
  std::string out;
  while (st.Step()) {
    if (!out.empty()) out += '\n';
    out += st.Text(0);
  }
  return out;
}

store::StoreHealth SqliteStore::Health() noexcept {
  return HealthOf(LatestSchemaVersion(), [this] { return SchemaVersion(); });
}

void SqliteStore::Backup(const std::string& path) {
  if (path.empty()) throw Error(ErrorKind::kInvalidArgument, "the backup path is empty");
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    throw Error(ErrorKind::kConflict,
                "the backup target '" + path + "' already exists; choose a new file name");
  }
  // VACUUM INTO reads one consistent snapshot (a read transaction, so in WAL mode neither
  // readers nor the writer wait for it) and writes a compact copy to `path`.
  static constexpr const char* kVacuumInto = "VACUUM INTO ?1";
  if (in_memory_) {
    std::lock_guard<std::mutex> lock(writer_mutex_);
    writer_->Prepare(kVacuumInto).BindText(1, path).Run();
  } else {
    // A connection of its own: a backup of a large database takes a while and should not
    // hold one of the pooled readers.
    Connection c(options_.path, kOpenFlags & ~SQLITE_OPEN_CREATE, options_.busy_timeout_ms);
    c.Prepare(kVacuumInto).BindText(1, path).Run();
  }
  // Make the copy durable before reporting success.
  FsyncPath(path);
  const auto dir = std::filesystem::path(path).parent_path();
  FsyncPath(dir.empty() ? std::string(".") : dir.string());
}

}  // namespace magcal::storage
