// The tables migrate-store copies cell by cell (plain_tables.h).

#include "plain_tables.h"

#include <utility>

namespace magcal::storage::dump {

namespace {

std::vector<PlainTable> WithQueries(std::vector<PlainTable> tables) {
  for (PlainTable& t : tables) {
    std::string order;
    for (std::size_t i = 0; i < t.key_columns; ++i) {
      order += (i ? ", " : "") + std::string(t.columns[i].name);
    }
    const std::string columns = ColumnList(t);
    std::string values;
    for (std::size_t i = 0; i < t.columns.size(); ++i) {
      values += (i ? ", $" : "$") + std::to_string(i + 1);
    }
    t.select_all = "SELECT " + columns + " FROM " + t.name + " ORDER BY " + order;
    t.insert = "INSERT INTO " + std::string(t.name) + " (" + columns + ")" +
               (t.identity_key ? " OVERRIDING SYSTEM VALUE" : "") + " VALUES (" + values + ")";
    t.select_by_key = "SELECT " + columns + " FROM " + t.name + " WHERE " + KeyCondition(t);
    t.count = "SELECT count(*) FROM " + std::string(t.name);
    t.continue_identity = "SELECT setval(pg_get_serial_sequence('" + std::string(t.name) + "', '" +
                          t.columns[0].name + "'), $1)";
  }
  return tables;
}

// 0004_stations.sql, 0005_station_run_ordinals.sql: a station's records.
std::vector<PlainTable> StationTables() {
  using enum CellType;
  return {
      {"check_standards",
       {{"station_id", kText},
        {"serial", kText},
        {"interval_s", kInt},
        {"registered_by", kText},
        {"created_us", kInt}},
       2},
      {"station_runs",
       {{"calibration_seq", kInt},
        {"station_id", kText},
        {"kind", kText},
        {"serial", kText},
        {"calibration_id", kText},
        {"quality_passed", kBool},
        {"created_us", kInt},
        {"monitored", kText},
        {"series_ordinal", kOptionalInt}},
       1},
      {"station_events",
       {{"seq", kInt},
        {"station_id", kText},
        {"kind", kText},
        {"text", kText},
        {"who", kText},
        {"at_us", kInt},
        {"created_us", kInt}},
       1,
       true},
  };
}

// 0006_thermal_sets.sql: thermal parameter sets and the plateaus each was fitted on.
std::vector<PlainTable> ThermalTables() {
  using enum CellType;
  return {
      {"thermal_sets",
       {{"seq", kInt},
        {"id", kText},
        {"serial", kText},
        {"version", kInt},
        {"created_us", kInt},
        {"unit", kText},
        {"m11", kReal},
        {"m12", kReal},
        {"m13", kReal},
        {"m21", kReal},
        {"m22", kReal},
        {"m23", kReal},
        {"m31", kReal},
        {"m32", kReal},
        {"m33", kReal},
        {"c1", kReal},
        {"c2", kReal},
        {"c3", kReal},
        {"parameter_digest", kText},
        {"temperature", kText},
        {"document", kText},
        {"request", kText}},
       1,
       true},
      {"thermal_set_plateaus",
       {{"thermal_seq", kInt}, {"position", kInt}, {"calibration_seq", kInt}},
       2},
  };
}

// `columns` and the raw samples stored in the same row, as the body was received.
std::vector<PlainColumn> WithRawSamples(std::vector<PlainColumn> columns) {
  using enum CellType;
  for (const PlainColumn& c :
       {PlainColumn{"raw_content_type", kText}, PlainColumn{"raw_content_encoding", kText},
        PlainColumn{"raw_codec", kText}, PlainColumn{"raw_size_bytes", kInt},
        PlainColumn{"raw_sha256", kText}, PlainColumn{"raw_data", kBlob}}) {
    columns.push_back(c);
  }
  return columns;
}

// 0007_products.sql: installations and acceptance checks with their raw samples.
std::vector<PlainTable> ProductTables() {
  using enum CellType;
  return {
      {"installations",
       WithRawSamples({
           {"seq", kInt},
           {"id", kText},
           {"product_serial", kText},
           {"version", kOptionalInt},
           {"status", kText},
           {"created_us", kInt},
           {"sensor_serial", kText},
           {"factory_calibration_id", kText},
           {"factory_version", kInt},
           {"station_id", kText},
           {"host", kText},
           {"unit", kText},
           {"effective", kText},
           {"parameter_digest", kText},
           {"document", kText},
       }),
       1, true},
      {"acceptance_checks",
       WithRawSamples({
           {"seq", kInt},
           {"id", kText},
           {"subject", kText},
           {"serial", kText},
           {"set_version", kInt},
           {"passed", kBool},
           {"created_us", kInt},
           {"station_id", kText},
           {"document", kText},
       }),
       1, true},
  };
}

}  // namespace

const std::vector<PlainTable>& PlainTables() {
  static const std::vector<PlainTable> tables = [] {
    std::vector<PlainTable> all;
    for (auto part : {StationTables(), ThermalTables(), ProductTables()}) {
      all.insert(all.end(), part.begin(), part.end());
    }
    return WithQueries(std::move(all));
  }();
  return tables;
}

std::string ColumnList(const PlainTable& t) {
  std::string out;
  for (const PlainColumn& c : t.columns) out += (out.empty() ? "" : ", ") + std::string(c.name);
  return out;
}

std::string KeyCondition(const PlainTable& t, int first) {
  std::string out;
  for (std::size_t i = 0; i < t.key_columns; ++i) {
    out += (i ? " AND " : "") + std::string(t.columns[i].name) + " = $" +
           std::to_string(first + static_cast<int>(i));
  }
  return out;
}

std::string DescribeKey(const PlainTable& t, const PlainRow& row) {
  std::string out = std::string(t.name) + " (";
  for (std::size_t i = 0; i < t.key_columns && i < row.size(); ++i) {
    out += (i ? ", " : "") + std::string(t.columns[i].name) + " ";
    if (const auto* n = std::get_if<std::int64_t>(&row[i])) out += std::to_string(*n);
    if (const auto* s = std::get_if<std::string>(&row[i])) out += "'" + *s + "'";
  }
  return out + ")";
}

}  // namespace magcal::storage::dump
