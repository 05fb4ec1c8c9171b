// PostgresStore: options, opening, migrating, health and backup.
// Calibrations are in postgres_calibrations.cc, API keys in postgres_api_keys.cc.

#include "magcal/storage/postgres_store.h"

#include "magcal/storage/migrations.h"
#include "postgres_store_internal.h"
#include "store_rules.h"

namespace magcal::storage {
namespace {

constexpr const char* kCreateVersionTable =
    "CREATE TABLE IF NOT EXISTS magcal_schema_version ("
    "version integer PRIMARY KEY, name text NOT NULL, "
    "applied_at timestamptz NOT NULL DEFAULT now())";
constexpr const char* kSelectSchemaVersion =
    "SELECT coalesce(max(version), 0) FROM magcal_schema_version";
constexpr const char* kRecordVersion =
    "INSERT INTO magcal_schema_version (version, name) VALUES ($1, $2)";

int CurrentVersion(pg::Connection& c) {
  return static_cast<int>(c.Exec(kSelectSchemaVersion, {}, "reading the schema version").Int(0, 0));
}

// Brings the database to PostgresLatestSchemaVersion(), one migration per transaction, on a
// connection of its own that holds the session-level migration lock: a second process
// starting at the same time waits, then finds the work done. Closing the connection
// releases the lock.
void Migrate(const pg::ConnectSettings& settings) {
  pg::Connection c(settings);
  const std::string target = pg::RedactConninfo(settings.conninfo);
  c.Exec("SELECT pg_advisory_lock($1)", pg::Params().Int(kMigrationLockKey),
         "waiting for the migration lock");
  c.ExecScript(kCreateVersionTable, "creating the table magcal_schema_version");
  const int latest = PostgresLatestSchemaVersion();
  for (int version = CurrentVersion(c); version < latest; version = CurrentVersion(c)) {
    if (version < 0) break;
    const Migration& m = PostgresMigrations()[static_cast<std::size_t>(version)];
    pg::Transaction tx(c);
    try {
      c.ExecScript(std::string(m.sql).c_str(), "applying migration " + std::string(m.name));
      c.Exec(kRecordVersion, pg::Params().Int(m.version).Text(m.name),
             "recording the schema version");
    } catch (const store::StorageError& e) {
      throw store::StorageError(
          e.kind(), "migration " + std::string(m.name) + " of " + target + " failed: " + e.what(),
          e.backend_code());
    }
    tx.Commit();
  }
  if (const int version = CurrentVersion(c); version > latest) {
    throw NewerSchemaError(target, version, latest);
  }
}

}  // namespace

bool IsPostgresConninfo(const std::string& target) {
  if (target.starts_with("postgresql://") || target.starts_with("postgres://")) return true;
  return target.find('=') != std::string::npos &&
         (target.find("dbname") != std::string::npos || target.find("host") != std::string::npos);
}

std::string RedactPostgresConninfo(const std::string& conninfo) {
  return pg::RedactConninfo(conninfo);
}

bool PostgresStoreOptions::IsValid(std::string* why) const {
  std::string problem;
  if (conninfo.empty()) {
    problem = "the PostgreSQL connection string is empty";
  } else if (pool_size < 1 || pool_size > 256) {
    problem = "pool_size must be between 1 and 256, not " + std::to_string(pool_size);
  } else if (acquire_timeout_ms < 0 || acquire_timeout_ms > 600000) {
    problem = "acquire_timeout_ms must be between 0 and 600000, not " +
              std::to_string(acquire_timeout_ms);
  } else if (connect_timeout_s < 2 || connect_timeout_s > 600) {
    problem =
        "connect_timeout_s must be between 2 and 600, not " + std::to_string(connect_timeout_s);
  } else if (statement_timeout_ms < 100) {
    problem =
        "statement_timeout_ms must be at least 100, not " + std::to_string(statement_timeout_ms);
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

PostgresStore::PostgresStore(const PostgresStoreOptions& options)
    : pool_(std::make_unique<pg::Pool>(
          pg::ConnectSettings{options.conninfo, options.connect_timeout_s,
                              options.statement_timeout_ms, "magcal"},
          options.pool_size, std::chrono::milliseconds(options.acquire_timeout_ms))) {}

PostgresStore::~PostgresStore() = default;

std::unique_ptr<PostgresStore> PostgresStore::Open(const PostgresStoreOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error(ErrorKind::kInvalidArgument, why);
  std::unique_ptr<PostgresStore> s(new PostgresStore(options));
  Migrate(s->pool_->settings());
  return s;
}

int PostgresStore::SchemaVersion() {
  return Read<int>([](pg::Connection& c) { return CurrentVersion(c); });
}

store::StoreHealth PostgresStore::Health() noexcept {
  return HealthOf(PostgresLatestSchemaVersion(), [this] { return SchemaVersion(); });
}

void PostgresStore::Backup(const std::string& path) {
  throw store::StorageError(
      ErrorKind::kUnavailable,
      "the PostgreSQL store writes no backup file (asked for '" + path +
          "'); copy the database with pg_dump instead, e.g. 'pg_dump --format=custom "
          "--file=magcal.dump DBNAME', which reads one consistent snapshot without blocking "
          "the service",
      0);
}

}  // namespace magcal::storage
