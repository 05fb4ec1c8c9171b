#pragma once
// Thin RAII layer over the SQLite C API used by SqliteStore: a connection with a
// per-connection cache of prepared statements, a statement handle that resets itself,
// and a transaction that rolls back unless committed. Every failure becomes a
// store::StorageError carrying the extended SQLite result code.

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "magcal/store/records.h"
#include "magcal/store/storage_error.h"

namespace magcal::storage {

/// Maps an SQLite result code to a StorageError: constraint violations are conflicts,
/// a database that is busy, locked, unreadable, full or corrupt is unavailable,
/// anything else (misuse, a bug) is internal.
[[noreturn]] void ThrowSqlite(int code, std::string_view what, sqlite3* db);

/// A prepared statement borrowed from a Connection's cache. Resets and clears its
/// bindings when it goes out of scope, so the next user finds it fresh.
class Statement {
 public:
  Statement(sqlite3_stmt* stmt, sqlite3* db) : stmt_(stmt), db_(db) {}
  ~Statement() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Binding, 1-based like SQLite. Text and blobs are bound SQLITE_STATIC: the caller's
  // buffer must outlive the Step() calls (it always does: binding and stepping happen in
  // one function).
  Statement& Bind(int index, std::int64_t value);
  Statement& Bind(int index, double value);
  Statement& BindText(int index, std::string_view value);
  Statement& BindBlob(int index, std::string_view value);
  Statement& BindNull(int index);
  template <typename T>
  Statement& BindOptional(int index, const std::optional<T>& value) {
    return value ? Bind(index, *value) : BindNull(index);
  }

  /// Advances: true when a row is available, false when done. Throws on error.
  bool Step();
  /// Steps a statement that returns no rows.
  void Run();

  [[nodiscard]] bool IsNull(int col) const;
  [[nodiscard]] std::int64_t Int(int col) const;
  [[nodiscard]] double Real(int col) const;
  [[nodiscard]] std::string Text(int col) const;
  [[nodiscard]] std::optional<std::int64_t> OptionalInt(int col) const;
  /// A view of a blob or text column, valid until the next Step()/reset.
  [[nodiscard]] std::string_view Blob(int col) const;

 private:
  sqlite3_stmt* stmt_;
  sqlite3* db_;
};

/// The current row of a stepped Statement, as the row readers of store_rows.h and
/// store_dump.h read it.
struct StatementRow {
  const Statement& st;
  [[nodiscard]] std::int64_t Int(int col) const { return st.Int(col); }
  [[nodiscard]] std::optional<std::int64_t> OptionalInt(int col) const {
    return st.OptionalInt(col);
  }
  [[nodiscard]] double Real(int col) const { return st.Real(col); }
  [[nodiscard]] bool Bool(int col) const { return st.Int(col) != 0; }
  [[nodiscard]] std::string Text(int col) const { return st.Text(col); }
  [[nodiscard]] std::optional<std::string> OptionalText(int col) const {
    return st.IsNull(col) ? std::nullopt : std::optional<std::string>(st.Text(col));
  }
  [[nodiscard]] std::string Bytes(int col) const { return std::string(st.Blob(col)); }
};

/// One SQLite connection. Not thread-safe: SqliteStore hands each connection to one
/// thread at a time (the writer under a mutex, readers through a pool).
class Connection {
 public:
  /// Opens `filename` (a path, or a "file:" URI) with `flags`, and applies the settings
  /// every connection of the store needs: extended result codes, foreign keys ON (they
  /// are per connection and off by default), busy_timeout, synchronous=FULL.
  Connection(const std::string& filename, int flags, int busy_timeout_ms);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// The cached prepared statement for `sql`. `sql` must have static storage duration
  /// (a string literal): the cache is keyed by its address, which costs no hashing of
  /// the text on the hot read path.
  Statement Prepare(const char* sql);

  /// Runs one or more statements without results (DDL, PRAGMA, BEGIN/COMMIT).
  void Exec(const char* sql);
  /// The single integer a PRAGMA or SELECT answers (0 if it answers no row).
  std::int64_t QueryInt(const char* sql);
  /// The single text a PRAGMA or SELECT answers ("" if no row).
  std::string QueryText(const char* sql);

  [[nodiscard]] sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::unordered_map<const char*, sqlite3_stmt*> cache_;
};

/// A transaction that rolls back in its destructor unless Commit() succeeded.
class Transaction {
 public:
  enum class Mode { kDeferred, kImmediate };
  /// kImmediate takes the write lock at BEGIN, so a write transaction never fails later
  /// with SQLITE_BUSY on lock upgrade (busy_timeout covers the wait for the lock).
  Transaction(Connection& connection, Mode mode);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void Commit();

 private:
  Connection& connection_;
  bool done_ = false;
};

/// Id, time and (when `versioned`) the next version of `serial`'s one sequence (calibrations
/// and thermal sets), read on the writer inside its transaction (sqlite_calibrations.cc).
/// created_at strictly increases in commit order even if the system clock steps back, so
/// `updated_since` polling never misses a later commit.
store::Assigned AssignNext(Connection& w, std::string_view serial, bool versioned);

}  // namespace magcal::storage
