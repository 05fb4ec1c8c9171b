#pragma once
// Thin RAII layer over libpq used by PostgresStore: statement parameters (always bound,
// sent in binary with explicit types), results (binary format, read by column type), a
// connection with a per-connection cache of prepared statements, and a transaction that
// rolls back unless committed. Every failure becomes a store::StorageError whose message
// names what failed and the SQLSTATE; no message ever contains the connection password.

#include <libpq-fe.h>

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "magcal/store/storage_error.h"

namespace magcal::storage::pg {

/// The parameters of one statement, $1, $2, ... in the order they are added. Text and bytes
/// refer to the caller's memory, which must outlive the call the parameters are passed to.
class Params {
 public:
  Params& Int(std::int64_t value);
  Params& Real(double value);
  Params& Bool(bool value);
  Params& Text(std::string_view value);
  Params& Bytes(std::string_view value);
  Params& OptionalInt(const std::optional<std::int64_t>& value);
  Params& OptionalText(const std::optional<std::string>& value);

  [[nodiscard]] int size() const { return static_cast<int>(values_.size()); }
  [[nodiscard]] const Oid* types() const { return types_.data(); }
  [[nodiscard]] const char* const* values() const { return values_.data(); }
  [[nodiscard]] const int* lengths() const { return lengths_.data(); }
  [[nodiscard]] const int* formats() const { return formats_.data(); }

 private:
  Params& Add(Oid type, const char* data, std::size_t length);
  Params& Null(Oid type);
  Params& AddScratch(Oid type, std::uint64_t big_endian_bits, std::size_t length);

  std::vector<Oid> types_;
  std::vector<const char*> values_;
  std::vector<int> lengths_;
  std::vector<int> formats_;
  std::deque<std::uint64_t> scratch_;  // stable addresses for the numbers' binary forms
};

/// A result in binary format. Columns are read according to their type.
class Result {
 public:
  explicit Result(PGresult* result) : result_(result) {}
  ~Result() { PQclear(result_); }
  Result(Result&& other) noexcept : result_(other.result_) { other.result_ = nullptr; }
  Result& operator=(Result&&) = delete;
  Result(const Result&) = delete;
  Result& operator=(const Result&) = delete;

  [[nodiscard]] int Rows() const { return PQntuples(result_); }
  /// The number of rows an INSERT/UPDATE/DELETE affected.
  [[nodiscard]] std::int64_t Affected() const;
  [[nodiscard]] bool IsNull(int row, int col) const;
  /// An int2, int4 or int8 column.
  [[nodiscard]] std::int64_t Int(int row, int col) const;
  [[nodiscard]] std::optional<std::int64_t> OptionalInt(int row, int col) const;
  [[nodiscard]] double Real(int row, int col) const;
  [[nodiscard]] bool Bool(int row, int col) const;
  /// A text or bytea column; "" for NULL.
  [[nodiscard]] std::string Text(int row, int col) const;
  /// A view of a text or bytea column, valid while this result lives.
  [[nodiscard]] std::string_view Bytes(int row, int col) const;

 private:
  [[noreturn]] void WrongType(int col, const char* wanted) const;
  PGresult* result_;
};

/// Row `row` of a Result, as the row readers of store_rows.h and store_dump.h read it.
struct RowView {
  const Result& r;
  int row = 0;
  [[nodiscard]] std::int64_t Int(int col) const { return r.Int(row, col); }
  [[nodiscard]] std::optional<std::int64_t> OptionalInt(int col) const {
    return r.OptionalInt(row, col);
  }
  [[nodiscard]] double Real(int col) const { return r.Real(row, col); }
  [[nodiscard]] bool Bool(int col) const { return r.Bool(row, col); }
  [[nodiscard]] std::string Text(int col) const { return r.Text(row, col); }
  [[nodiscard]] std::optional<std::string> OptionalText(int col) const {
    return r.IsNull(row, col) ? std::nullopt : std::optional<std::string>(r.Text(row, col));
  }
  [[nodiscard]] std::string Bytes(int col) const { return r.Text(row, col); }
};

/// How to reach the server. `conninfo` is a libpq URI or key=value string; it may hold a
/// password, so it is never put into a message (see RedactConninfo).
struct ConnectSettings {
  std::string conninfo;
  int connect_timeout_s = 5;
  int statement_timeout_ms = 30000;
  std::string application_name = "magcal";
};

/// `conninfo` without its password, for messages and logs: "host=… port=… dbname=… user=…"
/// (only the keys it sets; "(unparsable connection string)" if libpq cannot parse it).
std::string RedactConninfo(const std::string& conninfo);

/// One libpq connection. Not thread-safe: the pool hands it to one thread at a time.
class Connection {
 public:
  /// Connects, and sets statement_timeout and synchronous_commit = on for the session.
  /// Throws StorageError (kUnavailable) naming the redacted target if that fails.
  explicit Connection(const ConnectSettings& settings);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Runs `sql` (a string literal: prepared once per connection, cached by its address)
  /// with `params`. `what` says what the statement is for, in error messages.
  Result Exec(const char* sql, const Params& params, std::string_view what);
  /// Runs `sql` without preparing it (one statement with parameters).
  Result ExecOnce(const std::string& sql, const Params& params, std::string_view what);
  /// Runs one or more statements without parameters or results (DDL, BEGIN/COMMIT). Only
  /// for SQL written in this program, never for anything built from input.
  void ExecScript(const char* sql, std::string_view what);

  /// False once the connection to the server is lost; the pool then drops it.
  [[nodiscard]] bool Usable() const;
  /// True when no transaction is open (a connection returned to the pool must be).
  [[nodiscard]] bool Idle() const;
  [[nodiscard]] PGconn* handle() const { return conn_; }

 private:
  [[noreturn]] void Fail(PGresult* result, std::string_view what);
  Result Check(PGresult* result, std::string_view what);

  PGconn* conn_ = nullptr;
  std::string target_;                                     // the redacted conninfo, for messages
  std::unordered_map<const char*, std::string> prepared_;  // sql -> statement name
};

/// A transaction that rolls back in its destructor unless Commit() succeeded.
class Transaction {
 public:
  explicit Transaction(Connection& connection);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void Commit();

 private:
  Connection& connection_;
  bool done_ = false;
};

}  // namespace magcal::storage::pg
