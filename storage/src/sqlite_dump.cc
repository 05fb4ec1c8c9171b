// SqliteDumpSource: the rows of a magcal SQLite database, read in one snapshot.

#include <filesystem>

#include "magcal/storage/migrations.h"
#include "sqlite_connection.h"
#include "store_dump.h"

namespace magcal::storage::dump {
namespace {

// No SQLITE_OPEN_CREATE: a missing file is an error, not a new empty database.
constexpr int kSourceFlags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX;

constexpr const char* kSelectSensors =
    "SELECT " MAGCAL_DUMP_SENSOR_COLUMNS " FROM sensors ORDER BY serial";
constexpr const char* kSelectCalibrations =
    "SELECT " MAGCAL_DUMP_CALIBRATION_COLUMNS " FROM calibrations ORDER BY seq";
constexpr const char* kSelectRaw =
    "SELECT " MAGCAL_DUMP_RAW_COLUMNS " FROM raw_samples WHERE calibration_seq = ?1";
constexpr const char* kSelectIdempotency =
    "SELECT " MAGCAL_DUMP_IDEMPOTENCY_COLUMNS " FROM idempotency ORDER BY scope, key";
constexpr const char* kSelectApiKeys =
    "SELECT " MAGCAL_DUMP_API_KEY_COLUMNS " FROM api_keys ORDER BY created_us, id";

[[noreturn]] void NotASource(const std::string& path, const std::string& why) {
  throw Error(ErrorKind::kInvalidArgument,
              "the source '" + path + "' is not a magcal SQLite database at schema version " +
                  std::to_string(LatestSchemaVersion()) + ": " + why);
}

}  // namespace

SqliteDumpSource::SqliteDumpSource(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) NotASource(path, "no such file");
  int version = 0;
  try {
    connection_ = std::make_unique<Connection>(path, kSourceFlags, 10000);
    connection_->Exec("PRAGMA query_only = ON");
    // One read transaction for the whole copy: every later SELECT sees this snapshot.
    connection_->Exec("BEGIN DEFERRED");
    version = static_cast<int>(connection_->QueryInt("PRAGMA user_version"));
    connection_->QueryInt("SELECT count(*) FROM sqlite_schema");
  } catch (const store::StorageError& e) {
    NotASource(path, e.what());
  }
  if (version != LatestSchemaVersion()) {
    NotASource(path, version == 0 ? std::string("it has no magcal schema (user_version 0)")
                                  : "its schema version is " + std::to_string(version) +
                                        (version < LatestSchemaVersion()
                                             ? "; start this magcal-server on it once (it "
                                               "migrates the file), then migrate"
                                             : "; use the newer magcal release that wrote it"));
  }
}

SqliteDumpSource::~SqliteDumpSource() {
  // Ends the read transaction (nothing was written); never throws.
  if (connection_ && sqlite3_get_autocommit(connection_->handle()) == 0) {
    sqlite3_exec(connection_->handle(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void SqliteDumpSource::ForEachSensor(const std::function<void(const SensorRow&)>& visit) {
  Statement st = connection_->Prepare(kSelectSensors);
  while (st.Step()) visit(ReadSensorRow(StatementRow{st}));
}

void SqliteDumpSource::ForEachCalibration(
    const std::function<void(const CalibrationRow&, const RawRow&)>& visit) {
  Statement st = connection_->Prepare(kSelectCalibrations);
  while (st.Step()) {
    const CalibrationRow row = ReadCalibrationRow(StatementRow{st});
    Statement raw = connection_->Prepare(kSelectRaw);
    raw.Bind(1, row.seq);
    if (!raw.Step()) {
      throw store::StorageError(ErrorKind::kInternal,
                                "the source '" + path_ + "' has no raw samples for calibration " +
                                    row.id() + "; nothing was copied",
                                0);
    }
    visit(row, ReadRawRow(StatementRow{raw}));
  }
}

void SqliteDumpSource::ForEachIdempotency(const std::function<void(const IdempotencyRow&)>& visit) {
  Statement st = connection_->Prepare(kSelectIdempotency);
  while (st.Step()) visit(ReadIdempotencyRow(StatementRow{st}));
}

void SqliteDumpSource::ForEachApiKey(const std::function<void(const ApiKeyRow&)>& visit) {
  Statement st = connection_->Prepare(kSelectApiKeys);
  while (st.Step()) visit(ReadApiKeyRow(StatementRow{st}));
}

void SqliteDumpSource::ForEachRow(const PlainTable& table,
                                  const std::function<void(const PlainRow&)>& visit) {
  Statement st = connection_->Prepare(table.select_all.c_str());
  PlainRow row(table.columns.size());
  while (st.Step()) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      const int col = static_cast<int>(i);
      if (st.IsNull(col)) {
        row[i] = std::monostate{};
      } else if (table.columns[i].type == CellType::kText) {
        row[i] = st.Text(col);
      } else if (table.columns[i].type == CellType::kReal) {
        row[i] = st.Real(col);
      } else if (table.columns[i].type == CellType::kBlob) {
        row[i] = std::string(st.Blob(col));
      } else {
        row[i] = st.Int(col);
      }
    }
    visit(row);
  }
}

}  // namespace magcal::storage::dump
