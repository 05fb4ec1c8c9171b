#pragma once
// The tables `migrate-store` copies row by row with no logic of their own (store_dump.h): each
// column read and written by its type, the rows compared cell by cell after the copy. A table
// added by a migration and holding nothing the Store interface recreates is listed here, in the
// order it is copied (after the calibrations its rows may reference).

#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace magcal::storage::dump {

enum class CellType { kInt, kOptionalInt, kReal, kText, kBlob, kBool };

struct PlainColumn {
  const char* name;
  CellType type;
};

struct PlainTable {
  const char* name;
  std::vector<PlainColumn> columns;
  std::size_t key_columns = 1;  ///< the first ones: its primary key
  /// The key is PostgreSQL's GENERATED ALWAYS identity: the rows keep theirs and the sequence
  /// moves on past them.
  bool identity_key = false;
  // Its statements, made once and kept for the table's lifetime: both connections cache
  // prepared statements by the text's address. `select_all` orders by the key (SQLite);
  // the others are PostgreSQL's, with the key's values as $1, $2, … where they take one.
  std::string select_all{}, insert{}, select_by_key{}, count{}, continue_identity{};
};

/// A cell: an integer (a boolean as 0/1), a real, a text or blob, or NULL.
using PlainCell = std::variant<std::monostate, std::int64_t, double, std::string>;
using PlainRow = std::vector<PlainCell>;

/// check_standards, station_runs (with their series ordinals), station_events
/// (storage/migrations/0004_stations.sql, 0005_station_run_ordinals.sql), thermal_sets and
/// thermal_set_plateaus (0006_thermal_sets.sql), installations and acceptance_checks with
/// their raw samples as stored (0007_products.sql).
const std::vector<PlainTable>& PlainTables();

/// "a, b, c" of `t`'s columns.
std::string ColumnList(const PlainTable& t);

/// "a = $1 AND b = $2" of the key columns (PostgreSQL placeholders from `first`).
std::string KeyCondition(const PlainTable& t, int first = 1);

/// "(id=…, …)" of a row's key, for messages.
std::string DescribeKey(const PlainTable& t, const PlainRow& row);

}  // namespace magcal::storage::dump
