// PostgresDumpTarget: stored rows written into, and read back from, a PostgreSQL database
// inside the caller's transaction. Every value is a bound parameter.

#include "postgres_connection.h"
#include "store_dump.h"

namespace magcal::storage::dump {
namespace {

using pg::Params;
using pg::Result;

constexpr const char* kCountRows =
    "SELECT (SELECT count(*) FROM sensors), (SELECT count(*) FROM calibrations), "
    "(SELECT count(*) FROM raw_samples), (SELECT count(*) FROM idempotency), "
    "(SELECT count(*) FROM api_keys)";
constexpr const char* kInsertSensor = "INSERT INTO sensors (serial, first_seen_us) VALUES ($1, $2)";
constexpr const char* kSetCurrent =
    "UPDATE sensors SET current_version = $2, current_seq = $3, updated_us = $4 "
    "WHERE serial = $1";
// OVERRIDING SYSTEM VALUE: seq is GENERATED ALWAYS; the migrated rows keep theirs.
constexpr const char* kInsertCalibration =
    "INSERT INTO calibrations (" MAGCAL_DUMP_CALIBRATION_COLUMNS
    ") OVERRIDING SYSTEM VALUE VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, "
    "$14, $15, $16, $17, $18, $19, $20, $21, $22, $23, $24, $25, $26, $27, $28, $29, $30, $31, "
    "$32, $33, $34, $35)";
constexpr const char* kInsertRaw =
    "INSERT INTO raw_samples (" MAGCAL_DUMP_RAW_COLUMNS ") VALUES ($1, $2, $3, $4, $5, $6, $7)";
constexpr const char* kInsertIdempotency =
    "INSERT INTO idempotency (" MAGCAL_DUMP_IDEMPOTENCY_COLUMNS
    ") VALUES ($1, $2, $3, $4, $5, $6, $7)";
constexpr const char* kInsertApiKey = "INSERT INTO api_keys (" MAGCAL_DUMP_API_KEY_COLUMNS
                                      ") VALUES ($1, $2, $3, $4, $5, $6, $7, $8)";
constexpr const char* kContinueSeq =
    "SELECT setval(pg_get_serial_sequence('calibrations', 'seq'), $1)";

constexpr const char* kSelectSensor =
    "SELECT " MAGCAL_DUMP_SENSOR_COLUMNS " FROM sensors WHERE serial = $1";
constexpr const char* kSelectCalibration =
    "SELECT " MAGCAL_DUMP_CALIBRATION_COLUMNS " FROM calibrations WHERE seq = $1";
constexpr const char* kSelectRaw =
    "SELECT " MAGCAL_DUMP_RAW_COLUMNS " FROM raw_samples WHERE calibration_seq = $1";
constexpr const char* kSelectIdempotency =
    "SELECT " MAGCAL_DUMP_IDEMPOTENCY_COLUMNS " FROM idempotency WHERE scope = $1 AND key = $2";
constexpr const char* kSelectApiKey =
    "SELECT " MAGCAL_DUMP_API_KEY_COLUMNS " FROM api_keys WHERE id = $1";

}  // namespace

std::array<std::int64_t, 5> PostgresDumpTarget::CountRows() {
  const Result r = c_.Exec(kCountRows, {}, "counting rows");
  std::array<std::int64_t, 5> out{};
  for (int i = 0; i < 5; ++i) out[static_cast<std::size_t>(i)] = r.Int(0, i);
  return out;
}

void PostgresDumpTarget::InsertSensor(const SensorRow& row) {
  c_.Exec(kInsertSensor, Params().Text(row.serial).Int(row.first_seen_us), "copying a sensor");
}

void PostgresDumpTarget::SetCurrent(const SensorRow& row) {
  if (!row.current_version && !row.current_seq && !row.updated_us) return;
  c_.Exec(kSetCurrent,
          Params()
              .Text(row.serial)
              .OptionalInt(row.current_version)
              .OptionalInt(row.current_seq)
              .OptionalInt(row.updated_us),
          "copying a sensor's current parameter set");
}

void PostgresDumpTarget::InsertCalibration(const CalibrationRow& row, const RawRow& raw) {
  Params p;
  p.Int(row.seq).OptionalInt(row.version).Int(row.created_us).Bool(row.quality_passed);
  for (const std::string& text : row.texts) p.Text(text);
  for (const double real : row.reals) p.Real(real);
  c_.Exec(kInsertCalibration, p, "copying a calibration");
  c_.Exec(kInsertRaw,
          Params()
              .Int(raw.calibration_seq)
              .Text(raw.content_type)
              .Text(raw.content_encoding)
              .Text(raw.codec)
              .Int(raw.size_bytes)
              .Text(raw.sha256)
              .Bytes(raw.data),
          "copying raw samples");
}

void PostgresDumpTarget::InsertIdempotency(const IdempotencyRow& row) {
  c_.Exec(kInsertIdempotency,
          Params()
              .Text(row.scope)
              .Text(row.key)
              .Text(row.fingerprint)
              .Int(row.calibration_seq)
              .Int(row.answer_status)
              .Text(row.answer_body)
              .Int(row.created_us),
          "copying an idempotency record");
}

void PostgresDumpTarget::InsertApiKey(const ApiKeyRow& row) {
  c_.Exec(kInsertApiKey,
          Params()
              .Text(row.id)
              .Text(row.role)
              .Text(row.label)
              .Text(row.salt)
              .Text(row.secret_sha256)
              .Int(row.created_us)
              .OptionalInt(row.revoked_us)
              .OptionalText(row.station_id),
          "copying an API key");
}

void PostgresDumpTarget::ContinueSeqAfter(std::int64_t max_seq) {
  if (max_seq < 1) return;
  c_.Exec(kContinueSeq, Params().Int(max_seq), "moving the calibration sequence on");
}

std::optional<SensorRow> PostgresDumpTarget::FindSensor(const std::string& serial) {
  const Result r = c_.Exec(kSelectSensor, Params().Text(serial), "reading a migrated sensor");
  if (r.Rows() == 0) return std::nullopt;
  return ReadSensorRow(pg::RowView{r, 0});
}

std::optional<CalibrationRow> PostgresDumpTarget::FindCalibration(std::int64_t seq) {
  const Result r = c_.Exec(kSelectCalibration, Params().Int(seq), "reading a migrated calibration");
  if (r.Rows() == 0) return std::nullopt;
  return ReadCalibrationRow(pg::RowView{r, 0});
}

std::optional<RawRow> PostgresDumpTarget::FindRaw(std::int64_t calibration_seq) {
  const Result r =
      c_.Exec(kSelectRaw, Params().Int(calibration_seq), "reading migrated raw samples");
  if (r.Rows() == 0) return std::nullopt;
  return ReadRawRow(pg::RowView{r, 0});
}

std::optional<IdempotencyRow> PostgresDumpTarget::FindIdempotency(const std::string& scope,
                                                                  const std::string& key) {
  const Result r = c_.Exec(kSelectIdempotency, Params().Text(scope).Text(key),
                           "reading a migrated idempotency record");
  if (r.Rows() == 0) return std::nullopt;
  return ReadIdempotencyRow(pg::RowView{r, 0});
}

std::optional<ApiKeyRow> PostgresDumpTarget::FindApiKey(const std::string& id) {
  const Result r = c_.Exec(kSelectApiKey, Params().Text(id), "reading a migrated API key");
  if (r.Rows() == 0) return std::nullopt;
  return ReadApiKeyRow(pg::RowView{r, 0});
}

namespace {

void AddCell(Params& p, CellType type, const PlainCell& cell) {
  if (std::holds_alternative<std::monostate>(cell)) {
    p.OptionalInt(std::nullopt);  // NULL; only kOptionalInt columns hold one
  } else if (const auto* text = std::get_if<std::string>(&cell)) {
    if (type == CellType::kBlob) {
      p.Bytes(*text);
    } else {
      p.Text(*text);
    }
  } else if (const auto* real = std::get_if<double>(&cell)) {
    p.Real(*real);
  } else if (type == CellType::kBool) {
    p.Bool(std::get<std::int64_t>(cell) != 0);
  } else {
    p.Int(std::get<std::int64_t>(cell));
  }
}

}  // namespace

void PostgresDumpTarget::InsertRow(const PlainTable& table, const PlainRow& row) {
  Params p;
  for (std::size_t i = 0; i < row.size(); ++i) AddCell(p, table.columns[i].type, row[i]);
  c_.Exec(table.insert.c_str(), p, "copying a row of " + std::string(table.name));
}

void PostgresDumpTarget::ContinueIdentityAfter(const PlainTable& table, std::int64_t max_key) {
  if (!table.identity_key || max_key < 1) return;
  c_.Exec(table.continue_identity.c_str(), Params().Int(max_key),
          "moving the sequence of " + std::string(table.name));
}

std::optional<PlainRow> PostgresDumpTarget::FindRow(const PlainTable& table, const PlainRow& row) {
  Params p;
  for (std::size_t i = 0; i < table.key_columns; ++i) AddCell(p, table.columns[i].type, row[i]);
  const Result r =
      c_.Exec(table.select_by_key.c_str(), p, "reading back a row of " + std::string(table.name));
  if (r.Rows() == 0) return std::nullopt;
  PlainRow out(table.columns.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int col = static_cast<int>(i);
    if (r.IsNull(0, col)) continue;
    switch (table.columns[i].type) {
      case CellType::kText:
      case CellType::kBlob:
        out[i] = r.Text(0, col);
        break;
      case CellType::kReal:
        out[i] = r.Real(0, col);
        break;
      case CellType::kBool:
        out[i] = std::int64_t{r.Bool(0, col) ? 1 : 0};
        break;
      case CellType::kInt:
      case CellType::kOptionalInt:
        out[i] = r.Int(0, col);
        break;
    }
  }
  return out;
}

std::int64_t PostgresDumpTarget::CountRows(const PlainTable& table) {
  return c_.Exec(table.count.c_str(), {}, "counting rows").Int(0, 0);
}

}  // namespace magcal::storage::dump
