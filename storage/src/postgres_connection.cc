#include "postgres_connection.h"

#include <endian.h>

#include <cstdlib>
#include <cstring>
#include <limits>

namespace magcal::storage::pg {
namespace {

// Type OIDs of the built-in types (fixed since PostgreSQL 7; catalog/pg_type.dat).
constexpr Oid kBoolOid = 16;
constexpr Oid kByteaOid = 17;
constexpr Oid kInt8Oid = 20;
constexpr Oid kInt2Oid = 21;
constexpr Oid kInt4Oid = 23;
constexpr Oid kTextOid = 25;
constexpr Oid kFloat8Oid = 701;
constexpr int kBinary = 1;

// The SQLSTATE as the server encodes it internally (MAKE_SQLSTATE: 6 bits per character),
// a number that identifies it exactly, for StorageError::backend_code().
int EncodeSqlState(std::string_view state) {
  if (state.size() != 5) return 0;
  int code = 0;
  for (std::size_t i = 0; i < 5; ++i) code |= ((state[i] - '0') & 0x3F) << (6 * i);
  return code;
}

// Constraint violations are conflicts; a server that is going away, out of resources, timed
// out, or in a serialization/deadlock conflict is unavailable; anything else is a bug.
ErrorKind KindOf(std::string_view state) {
  if (state.starts_with("23")) return ErrorKind::kConflict;
  for (const char* unavailable : {"08", "40", "53", "54", "55", "57", "58", "XX"}) {
    if (state.starts_with(unavailable)) return ErrorKind::kUnavailable;
  }
  return ErrorKind::kInternal;
}

// libpq's messages end with a newline and may span lines; a log line wants one line.
std::string OneLine(const char* text) {
  std::string s = text != nullptr ? text : "";
  for (char& ch : s) {
    if (ch == '\n' || ch == '\r' || ch == '\t') ch = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// Belt and braces: libpq does not put the password into the messages magcal forwards, but
// should one ever appear (from the connection string or PGPASSWORD), it is cut out.
std::string Scrub(std::string message, const std::string& password) {
  std::vector<std::string> secrets = {password};
  if (const char* env = std::getenv("PGPASSWORD")) secrets.emplace_back(env);
  for (const std::string& secret : secrets) {
    if (secret.size() < 2) continue;
    for (auto pos = message.find(secret); pos != std::string::npos; pos = message.find(secret)) {
      message.replace(pos, secret.size(), "(password)");
    }
  }
  return message;
}

// The password of a connection string, or "" (or if it does not parse).
std::string PasswordOf(const std::string& conninfo) {
  PQconninfoOption* options = PQconninfoParse(conninfo.c_str(), nullptr);
  std::string password;
  for (auto* o = options; o != nullptr && o->keyword != nullptr; ++o) {
    if (std::strcmp(o->keyword, "password") == 0 && o->val != nullptr) password = o->val;
  }
  PQconninfoFree(options);
  return password;
}

}  // namespace

// ---- Params ------------------------------------------------------------------------------

Params& Params::Add(Oid type, const char* data, std::size_t length) {
  if (length > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw store::StorageError(ErrorKind::kInvalidArgument,
                              "a value of more than 2 GiB cannot be sent to PostgreSQL", 0);
  }
  // A null pointer would send SQL NULL: an empty value points at a static byte instead.
  static constexpr char kEmpty = 0;
  types_.push_back(type);
  values_.push_back(data != nullptr ? data : &kEmpty);
  lengths_.push_back(static_cast<int>(length));
  formats_.push_back(kBinary);
  return *this;
}

Params& Params::AddScratch(Oid type, std::uint64_t big_endian_bits, std::size_t length) {
  scratch_.push_back(big_endian_bits);
  return Add(type, reinterpret_cast<const char*>(&scratch_.back()), length);
}

Params& Params::Int(std::int64_t value) {
  return AddScratch(kInt8Oid, htobe64(static_cast<std::uint64_t>(value)), 8);
}

Params& Params::Real(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return AddScratch(kFloat8Oid, htobe64(bits), 8);
}

Params& Params::Bool(bool value) {
  static constexpr char kTrue = 1, kFalse = 0;
  return Add(kBoolOid, value ? &kTrue : &kFalse, 1);
}

Params& Params::Text(std::string_view value) { return Add(kTextOid, value.data(), value.size()); }

Params& Params::Bytes(std::string_view value) { return Add(kByteaOid, value.data(), value.size()); }

Params& Params::OptionalInt(const std::optional<std::int64_t>& value) {
  if (value) return Int(*value);
  return Null(kInt8Oid);
}

Params& Params::OptionalText(const std::optional<std::string>& value) {
  if (value) return Text(*value);
  return Null(kTextOid);
}

Params& Params::Null(Oid type) {
  types_.push_back(type);
  values_.push_back(nullptr);
  lengths_.push_back(0);
  formats_.push_back(kBinary);
  return *this;
}

// ---- Result ------------------------------------------------------------------------------

std::int64_t Result::Affected() const {
  const char* n = PQcmdTuples(result_);
  return n != nullptr && *n != '\0' ? std::strtoll(n, nullptr, 10) : 0;
}

bool Result::IsNull(int row, int col) const { return PQgetisnull(result_, row, col) != 0; }

void Result::WrongType(int col, const char* wanted) const {
  throw store::StorageError(ErrorKind::kInternal,
                            "PostgreSQL answered column " + std::to_string(col) +
                                " with type OID " + std::to_string(PQftype(result_, col)) +
                                ", expected " + wanted +
                                " (is the schema the one this binary expects?)",
                            0);
}

std::int64_t Result::Int(int row, int col) const {
  const char* p = PQgetvalue(result_, row, col);
  const int n = PQgetlength(result_, row, col);
  const Oid type = PQftype(result_, col);
  if (type == kInt8Oid && n == 8) {
    std::uint64_t v = 0;
    std::memcpy(&v, p, 8);
    return static_cast<std::int64_t>(be64toh(v));
  }
  if (type == kInt4Oid && n == 4) {
    std::uint32_t v = 0;
    std::memcpy(&v, p, 4);
    return static_cast<std::int32_t>(be32toh(v));
  }
  if (type == kInt2Oid && n == 2) {
    std::uint16_t v = 0;
    std::memcpy(&v, p, 2);
    return static_cast<std::int16_t>(be16toh(v));
  }
  WrongType(col, "an integer");
}

std::optional<std::int64_t> Result::OptionalInt(int row, int col) const {
  if (IsNull(row, col)) return std::nullopt;
  return Int(row, col);
}

double Result::Real(int row, int col) const {
  if (PQftype(result_, col) != kFloat8Oid || PQgetlength(result_, row, col) != 8) {
    WrongType(col, "double precision");
  }
  std::uint64_t bits = 0;
  std::memcpy(&bits, PQgetvalue(result_, row, col), 8);
  bits = be64toh(bits);
  double v = 0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

bool Result::Bool(int row, int col) const {
  if (PQftype(result_, col) != kBoolOid || PQgetlength(result_, row, col) != 1) {
    WrongType(col, "boolean");
  }
  return *PQgetvalue(result_, row, col) != 0;
}

std::string_view Result::Bytes(int row, int col) const {
  if (IsNull(row, col)) return {};
  return {PQgetvalue(result_, row, col), static_cast<std::size_t>(PQgetlength(result_, row, col))};
}

std::string Result::Text(int row, int col) const { return std::string(Bytes(row, col)); }

// ---- Connection --------------------------------------------------------------------------

std::string RedactConninfo(const std::string& conninfo) {
  PQconninfoOption* options = PQconninfoParse(conninfo.c_str(), nullptr);
  if (options == nullptr) return "(unparsable connection string)";
  std::string out;
  for (const char* key : {"host", "hostaddr", "port", "dbname", "user", "sslmode"}) {
    for (auto* o = options; o->keyword != nullptr; ++o) {
      if (std::strcmp(o->keyword, key) != 0 || o->val == nullptr || *o->val == '\0') continue;
      if (!out.empty()) out += ' ';
      out.append(key).append("=").append(o->val);
    }
  }
  PQconninfoFree(options);
  return out.empty() ? "(libpq defaults)" : out;
}

Connection::Connection(const ConnectSettings& settings)
    : target_(RedactConninfo(settings.conninfo)) {
  char* parse_error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(settings.conninfo.c_str(), &parse_error);
  PQfreemem(parse_error);  // never shown: libpq may quote the string, password and all
  if (parsed == nullptr) {
    throw store::StorageError(ErrorKind::kInvalidArgument,
                              "the PostgreSQL connection string does not parse (libpq refused "
                              "it; it is not repeated here because it may contain a password); "
                              "write it as postgresql://USER@HOST:PORT/DBNAME or "
                              "'host=HOST port=PORT dbname=DBNAME user=USER'",
                              0);
  }
  PQconninfoFree(parsed);
  const std::string connect_timeout = std::to_string(settings.connect_timeout_s);
  // Defaults first, the caller's string next (its settings win), then what the store
  // needs (they win over the string).
  const char* keys[] = {"application_name", "client_encoding",     "keepalives",
                        "keepalives_idle",  "keepalives_interval", "keepalives_count",
                        "dbname",           "connect_timeout",     nullptr};
  const char* values[] = {
      settings.application_name.c_str(), "UTF8", "1", "30", "10", "3", settings.conninfo.c_str(),
      connect_timeout.c_str(),           nullptr};
  conn_ = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (conn_ == nullptr || PQstatus(conn_) != CONNECTION_OK) {
    std::string why = conn_ != nullptr ? OneLine(PQerrorMessage(conn_)) : "out of memory";
    PQfinish(conn_);
    conn_ = nullptr;
    throw store::StorageError(ErrorKind::kUnavailable,
                              "cannot connect to PostgreSQL at " + target_ + ": " +
                                  Scrub(why, PasswordOf(settings.conninfo)),
                              0);
  }
  // The server's notices (e.g. "relation already exists, skipping") are not errors; libpq
  // would print them to stderr, between the service's JSON log lines.
  PQsetNoticeProcessor(
      conn_, [](void*, const char*) {}, nullptr);
  const std::string timeout = std::to_string(settings.statement_timeout_ms);
  try {
    ExecOnce(
        "SELECT set_config('statement_timeout', $1, false), "
        "set_config('synchronous_commit', 'on', false)",
        Params().Text(timeout), "setting statement_timeout and synchronous_commit");
  } catch (...) {
    PQfinish(conn_);  // the destructor does not run for a constructor that throws
    conn_ = nullptr;
    throw;
  }
}

Connection::~Connection() { PQfinish(conn_); }

bool Connection::Usable() const { return conn_ != nullptr && PQstatus(conn_) == CONNECTION_OK; }

bool Connection::Idle() const { return PQtransactionStatus(conn_) == PQTRANS_IDLE; }

void Connection::Fail(PGresult* result, std::string_view what) {
  const char* state_field =
      result != nullptr ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  const std::string state = state_field != nullptr ? state_field : "";
  const char* primary =
      result != nullptr ? PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY) : nullptr;
  const std::string why = OneLine(primary != nullptr ? primary : PQerrorMessage(conn_));
  PQclear(result);
  const bool lost = PQstatus(conn_) != CONNECTION_OK;
  std::string message = lost ? "the connection to PostgreSQL at " + target_ + " was lost while "
                             : "PostgreSQL error while ";
  message.append(what);
  message += ": " + (why.empty() ? std::string("no answer") : why);
  if (!state.empty()) message += " (SQLSTATE " + state + ")";
  if (!lost) message += " [server " + target_ + "]";
  const ErrorKind kind = lost ? ErrorKind::kUnavailable : KindOf(state);
  throw store::StorageError(kind, message, EncodeSqlState(state));
}

Result Connection::Check(PGresult* result, std::string_view what) {
  const ExecStatusType status = result != nullptr ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) Fail(result, what);
  return Result(result);
}

Result Connection::Exec(const char* sql, const Params& params, std::string_view what) {
  auto it = prepared_.find(sql);
  if (it == prepared_.end()) {
    const std::string name = "magcal_" + std::to_string(prepared_.size() + 1);
    Check(PQprepare(conn_, name.c_str(), sql, params.size(), params.types()), what);
    it = prepared_.emplace(sql, name).first;
  }
  return Check(PQexecPrepared(conn_, it->second.c_str(), params.size(), params.values(),
                              params.lengths(), params.formats(), kBinary),
               what);
}

Result Connection::ExecOnce(const std::string& sql, const Params& params, std::string_view what) {
  return Check(PQexecParams(conn_, sql.c_str(), params.size(), params.types(), params.values(),
                            params.lengths(), params.formats(), kBinary),
               what);
}

void Connection::ExecScript(const char* sql, std::string_view what) {
  Check(PQexec(conn_, sql), what);
}

// ---- Transaction -------------------------------------------------------------------------

Transaction::Transaction(Connection& connection) : connection_(connection) {
  connection_.ExecScript("BEGIN", "starting a transaction");
}

Transaction::~Transaction() {
  // Never throws (it runs while unwinding). A failed ROLLBACK needs no handling: the server
  // rolls back an open transaction when its connection closes, and the pool closes a
  // connection that is not idle when it comes back.
  if (!done_ && connection_.Usable() && !connection_.Idle()) {
    PQclear(PQexec(connection_.handle(), "ROLLBACK"));
  }
}

void Transaction::Commit() {
  PGresult* r = PQexec(connection_.handle(), "COMMIT");
  const bool ok = r != nullptr && PQresultStatus(r) == PGRES_COMMAND_OK &&
                  std::strcmp(PQcmdStatus(r), "COMMIT") == 0;
  PQclear(r);
  if (!ok) {
    throw store::StorageError(
        ErrorKind::kUnavailable,
        connection_.Usable()
            ? "PostgreSQL refused to commit a transaction (it had failed)"
            : "the connection to PostgreSQL was lost during COMMIT: the write may or may not "
              "have been stored (a retry with the same Idempotency-Key is safe)",
        0);
  }
  done_ = true;
}

}  // namespace magcal::storage::pg
