#include "sqlite_connection.h"

#include <limits>

namespace magcal::storage {

void ThrowSqlite(int code, std::string_view what, sqlite3* db) {
  ErrorKind kind = ErrorKind::kInternal;
  switch (code & 0xff) {
    case SQLITE_CONSTRAINT:
      kind = ErrorKind::kConflict;
      break;
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_CANTOPEN:
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
    case SQLITE_READONLY:
    case SQLITE_PERM:
    case SQLITE_NOMEM:
    case SQLITE_PROTOCOL:
      kind = ErrorKind::kUnavailable;
      break;
    default:
      break;
  }
  std::string message = "database error while ";
  message.append(what);
  message += ": ";
  // sqlite3_errmsg describes the connection's most recent error, which is this one when
  // the code came from that connection; sqlite3_errstr is the generic text otherwise.
  message += db != nullptr && sqlite3_extended_errcode(db) == code ? sqlite3_errmsg(db)
                                                                   : sqlite3_errstr(code);
  message += " (SQLite code " + std::to_string(code) + ")";
  throw store::StorageError(kind, message, code);
}

namespace {

int ToInt(std::size_t n, sqlite3* db) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    ThrowSqlite(SQLITE_TOOBIG, "binding a value larger than 2 GiB", db);
  }
  return static_cast<int>(n);
}

}  // namespace

Statement& Statement::Bind(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(stmt_, index, value);
  if (rc != SQLITE_OK) ThrowSqlite(rc, "binding a parameter", db_);
  return *this;
}

Statement& Statement::Bind(int index, double value) {
  const int rc = sqlite3_bind_double(stmt_, index, value);
  if (rc != SQLITE_OK) ThrowSqlite(rc, "binding a parameter", db_);
  return *this;
}

Statement& Statement::BindText(int index, std::string_view value) {
  const int rc =
      sqlite3_bind_text(stmt_, index, value.data(), ToInt(value.size(), db_), SQLITE_STATIC);
  if (rc != SQLITE_OK) ThrowSqlite(rc, "binding a parameter", db_);
  return *this;
}

Statement& Statement::BindBlob(int index, std::string_view value) {
  // A zero-length blob must still be a blob, not NULL: sqlite3_bind_blob binds NULL for a
  // null pointer, so point at a static byte when the view is empty.
  static constexpr char kEmpty = 0;
  const char* data = value.empty() ? &kEmpty : value.data();
  const int rc = sqlite3_bind_blob(stmt_, index, data, ToInt(value.size(), db_), SQLITE_STATIC);
  if (rc != SQLITE_OK) ThrowSqlite(rc, "binding a parameter", db_);
  return *this;
}

Statement& Statement::BindNull(int index) {
  const int rc = sqlite3_bind_null(stmt_, index);
  if (rc != SQLITE_OK) ThrowSqlite(rc, "binding a parameter", db_);
  return *this;
}

bool Statement::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  ThrowSqlite(sqlite3_extended_errcode(db_), "running a statement", db_);
}

void Statement::Run() {
  while (Step()) {
  }
}

bool Statement::IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

std::int64_t Statement::Int(int col) const { return sqlite3_column_int64(stmt_, col); }

double Statement::Real(int col) const { return sqlite3_column_double(stmt_, col); }

std::string Statement::Text(int col) const {
  const auto* p = sqlite3_column_text(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  if (p == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n));
}

std::optional<std::int64_t> Statement::OptionalInt(int col) const {
  if (IsNull(col)) return std::nullopt;
  return Int(col);
}

std::string_view Statement::Blob(int col) const {
  const void* p = sqlite3_column_blob(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  if (p == nullptr) return {};
  return std::string_view(static_cast<const char*>(p), static_cast<std::size_t>(n));
}

Connection::Connection(const std::string& filename, int flags, int busy_timeout_ms) {
  const int rc = sqlite3_open_v2(filename.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const int code = db_ != nullptr ? sqlite3_extended_errcode(db_) : rc;
    std::string what = "opening the database '" + filename + "'";
    try {
      ThrowSqlite(code, what, db_);
    } catch (...) {
      sqlite3_close_v2(db_);
      db_ = nullptr;
      throw;
    }
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, busy_timeout_ms);
  try {
    Exec("PRAGMA foreign_keys = ON; PRAGMA synchronous = FULL;");
  } catch (...) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw;
  }
}

Connection::~Connection() {
  for (auto& [sql, stmt] : cache_) sqlite3_finalize(stmt);
  sqlite3_close_v2(db_);
}

Statement Connection::Prepare(const char* sql) {
  auto it = cache_.find(sql);
  if (it == cache_.end()) {
    sqlite3_stmt* stmt = nullptr;
    const int rc = sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, &stmt, nullptr);
    if (rc != SQLITE_OK) ThrowSqlite(sqlite3_extended_errcode(db_), "preparing a statement", db_);
    it = cache_.emplace(sql, stmt).first;
  }
  return Statement(it->second, db_);
}

void Connection::Exec(const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  sqlite3_free(err);
  if (rc != SQLITE_OK) ThrowSqlite(sqlite3_extended_errcode(db_), "executing SQL", db_);
}

std::int64_t Connection::QueryInt(const char* sql) {
  Statement st = Prepare(sql);
  return st.Step() ? st.Int(0) : 0;
}

std::string Connection::QueryText(const char* sql) {
  Statement st = Prepare(sql);
  return st.Step() ? st.Text(0) : std::string();
}

Transaction::Transaction(Connection& connection, Mode mode) : connection_(connection) {
  connection_.Exec(mode == Mode::kImmediate ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED");
}

Transaction::~Transaction() {
  // Never throws: a destructor runs during stack unwinding when the transaction failed,
  // and a second exception then would call std::terminate. A failed ROLLBACK needs no
  // handling either: SQLite has then already rolled back itself (after an I/O error or
  // SQLITE_FULL) or rolls back the open transaction when the connection is closed, so no
  // half-written change can ever become visible.
  if (!done_ && sqlite3_get_autocommit(connection_.handle()) == 0) {
    sqlite3_exec(connection_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Transaction::Commit() {
  connection_.Exec("COMMIT");
  done_ = true;
}

}  // namespace magcal::storage
