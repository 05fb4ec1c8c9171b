#pragma once
// The SAX handler of a calibration submission's JSON body (request_json.cc):
// `samples.rows` straight into the SampleTable, everything else into a small DOM.
// A header of its own only to keep request_json.cc short; included there alone.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

#include "request_internal.h"

namespace magcal::wire::json_sax {

using internal::Column;
using nlohmann::json;

constexpr double kMaxId = static_cast<double>(std::numeric_limits<int>::max());

/// One cell buffered while the columns are not yet known (`rows` before `columns`).
struct Cell {
  double value;
  std::uint32_t row;
  std::uint16_t column;  // < kMaxColumns
  bool integral;
};

class RequestSax {
 public:
  RequestSax(magcal::SampleTable& table, ErrorCollector& errors, std::size_t body_size)
      : table_(table),
        errors_(errors),
        max_rows_(MaxRowsFor(body_size, 10)),
        max_values_(std::min(kMaxJsonValues, 1000 + body_size / 18)),
        max_cells_(std::min(kMaxBufferedCells, body_size / 4 + 64)) {}

  // ---- nlohmann SAX interface ----
  bool null() { return in_rows_ ? RowsScalar(0.0, false, "null") : Value(json(nullptr)); }
  bool boolean(bool v) { return in_rows_ ? RowsScalar(0.0, false, "a boolean") : Value(json(v)); }
  bool number_integer(json::number_integer_t v) {
    return in_rows_ ? RowsScalar(static_cast<double>(v), true, nullptr) : Value(json(v));
  }
  bool number_unsigned(json::number_unsigned_t v) {
    return in_rows_ ? RowsScalar(static_cast<double>(v), true, nullptr) : Value(json(v));
  }
  bool number_float(json::number_float_t v, const json::string_t& /*text*/) {
    return in_rows_ ? RowsScalar(v, false, nullptr) : Value(json(v));
  }
  bool string(json::string_t& v) {
    if (in_rows_) return RowsScalar(0.0, false, "a string");
    if (v.size() > kMaxJsonStringBytes) {
      return Refuse(Pointer(),
                    "A string is over " + std::to_string(kMaxJsonStringBytes) + " bytes.");
    }
    return Value(json(std::move(v)));
  }
  bool binary(json::binary_t& /*v*/) {
    return in_rows_ ? RowsScalar(0.0, false, "binary data") : Value(json());
  }
  bool start_object(std::size_t /*n*/) {
    if (in_rows_) return RowsStartContainer(false);
    if (stack_.size() >= kMaxJsonDepth) return TooDeep();
    if (!Value(json::object())) return false;
    stack_.push_back({last_, false, 0, {}});
    return true;
  }
  bool key(json::string_t& k) {
    if (in_rows_) return true;  // inside a skipped object
    if (k.size() > kMaxJsonStringBytes) {
      return Refuse(Pointer(),
                    "A member name is over " + std::to_string(kMaxJsonStringBytes) + " bytes.");
    }
    Level& top = stack_.back();
    if (top.node->contains(k)) {
      errors_.Malformed(Pointer() + "/" + EscapePointerToken(k),
                        "The member \"" + k + "\" appears twice.");
    }
    top.key = k;
    object_element_ = &(*top.node)[k];
    return true;
  }
  bool end_object() {
    if (in_rows_) return RowsEndContainer();
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t /*n*/) {
    if (in_rows_) return RowsStartContainer(true);
    if (stack_.size() >= kMaxJsonDepth) return TooDeep();
    if (!Value(json::array())) return false;
    if (AtSamplesRows()) {
      // The DOM keeps an empty array there, so the checks see that rows were an array.
      in_rows_ = true;
      rows_seen_ = true;
      StartRows();
      return true;
    }
    stack_.push_back({last_, true, 0, {}});
    return true;
  }
  bool end_array() {
    if (in_rows_) return RowsEndContainer();
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string& last_token, const json::exception& ex) {
    const std::string where = in_rows_ ? "/samples/rows/" + std::to_string(row_) : Pointer();
    if (ex.id == 406) {  // out_of_range.406: a number beyond the range of a double
      errors_.Unusable(where, "The number " + last_token + " (byte " + std::to_string(position) +
                                  ") is too large for a double.");
    } else {
      std::string what = ex.what();
      // nlohmann: "[json.exception.parse_error.101] parse error at line 1, column 5: ..."
      const auto bracket = what.find("] ");
      if (bracket != std::string::npos) what = what.substr(bracket + 2);
      errors_.Malformed(where, "The body is not valid JSON: " + what);
    }
    return false;
  }

  // ---- the fast path's shortcut (request_json_fast.h) ----
  /// True when the next value is an element of samples.rows (a row).
  [[nodiscard]] bool at_row() const { return in_rows_ && skip_ == 0 && row_depth_ == 0; }
  /// A row of `n` numbers at once: exactly the calls of its events (start_array, one
  /// number_unsigned/number_integer/number_float each, end_array), without the event dispatch.
  bool AddRow(const double* values, const bool* integral, std::size_t n) {
    if (!buffering_ && row_ < max_rows_ && row_ == table_.rows.size() && n == map_.roles.size() &&
        n <= kMaxColumns) {
      // The usual row, as those calls would store it: one sample, the right width. (A
      // second "samples" after buffered rows leaves row_ past the table's end: Apply then
      // stores nothing, and neither may this.)
      Sample& s = table_.rows.emplace_back();
      for (std::size_t i = 0; i < n; ++i) {
        if (map_.roles[i] != Column::kSegment) {
          internal::SetRowValue(table_, row_, s, map_.roles[i], values[i]);
        } else if (integral[i] && values[i] >= 0.0 && values[i] <= kMaxId) {
          s.segment = static_cast<int>(values[i]);
        } else {
          Apply(row_, i, values[i], integral[i]);  // reports it
        }
      }
      column_ = n;
      ++row_;
      return true;
    }
    if (!RowsStartContainer(true)) return false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!RowsScalar(values[i], integral[i], nullptr)) return false;
    }
    return RowsEndContainer();
  }

  // ---- after the parse ----
  [[nodiscard]] const json& root() const { return root_; }
  [[nodiscard]] bool rows_seen() const { return rows_seen_; }
  [[nodiscard]] const internal::ColumnMap& columns() const { return map_; }

  /// Called once the DOM is complete: maps the columns (if not done while
  /// parsing) and replays buffered cells into the table.
  void Finish() {
    if (!columns_mapped_) MapColumnsFromDom();
    if (buffering_ && map_.complete) {
      table_.rows.assign(row_arity_.size(), Sample{});
      for (const Cell& c : cells_) Apply(c.row, c.column, c.value, c.integral);
      for (std::size_t r = 0; r < row_arity_.size(); ++r) CheckArity(r, row_arity_[r]);
    }
    cells_ = {};
    table_.attitudes_known = map_.has_angles;
    if (!map_.complete) table_.rows.clear();
  }

 private:
  static constexpr std::size_t kBadRow = std::numeric_limits<std::size_t>::max();

  struct Level {
    json* node;
    bool is_array;
    std::size_t count;  ///< arrays: elements so far
    std::string key;    ///< objects: the current member
  };

  /// Records a problem that stops the parse (a cap is reached: nothing more is read).
  bool Refuse(std::string pointer, std::string message) {
    errors_.Malformed(std::move(pointer), std::move(message));
    return false;
  }
  bool TooDeep() {
    return Refuse(in_rows_ ? RowPointer() : Pointer(),
                  "The JSON nests deeper than " + std::to_string(kMaxJsonDepth) + " levels.");
  }

  bool Value(json&& v) {
    if (++values_ > max_values_) {
      return Refuse(Pointer(), "The body has more than " + std::to_string(max_values_) +
                                   " values outside samples.rows.");
    }
    if (stack_.empty()) {
      root_ = std::move(v);
      last_ = &root_;
    } else if (Level& top = stack_.back(); top.is_array) {
      top.node->push_back(std::move(v));
      last_ = &top.node->back();
      ++top.count;
    } else {
      *object_element_ = std::move(v);
      last_ = object_element_;
    }
    return true;
  }

  [[nodiscard]] bool AtSamplesRows() const {
    return stack_.size() == 2 && !stack_[0].is_array && stack_[0].key == "samples" &&
           !stack_[1].is_array && stack_[1].key == "rows";
  }

  /// Pointer of the innermost open container.
  [[nodiscard]] std::string Pointer() const {
    std::string p;
    for (std::size_t i = 0; i + 1 < stack_.size(); ++i) {
      p += '/';
      p += stack_[i].is_array ? std::to_string(stack_[i].count - 1)
                              : EscapePointerToken(stack_[i].key);
    }
    return p;
  }

  void MapColumnsFromDom() {
    columns_mapped_ = true;
    if (!root_.is_object()) return;
    const auto samples = root_.find("samples");
    if (samples == root_.end() || !samples->is_object()) return;
    const auto columns = samples->find("columns");
    if (columns == samples->end()) {
      errors_.Malformed("/samples/columns",
                        "The samples need a columns list, e.g. [\"segment\", \"yaw_deg\", "
                        "\"pitch_deg\", \"roll_deg\", \"vx\", \"vy\", \"vz\"].");
      return;
    }
    if (!columns->is_array()) {
      errors_.Malformed("/samples/columns", "columns must be an array of column names.");
      return;
    }
    std::vector<std::string> names;
    bool ok = true;
    for (std::size_t i = 0; i < columns->size(); ++i) {
      const json& c = (*columns)[i];
      if (!c.is_string()) {
        errors_.Malformed("/samples/columns/" + std::to_string(i),
                          "A column name must be a string.");
        ok = false;
      } else {
        names.push_back(c.get<std::string>());
      }
    }
    if (ok) map_ = internal::MapColumns(names, false, "/samples/columns", errors_);
  }

  void StartRows() {
    // Columns sent before rows (the usual order) let rows go straight into the table.
    if (stack_[1].node->contains("columns")) MapColumnsFromDom();
    buffering_ = !columns_mapped_;
    // Reserving the most rows this body can hold allocates address space only: pages are
    // touched row by row, and the vector never doubles (a doubling copy is 3x the rows).
    if (!buffering_) internal::ReserveRows(table_.rows, max_rows_);
  }

  // ---- rows mode ----
  void Bad(std::string pointer, std::string message) {
    if (errors_.count() >= kMaxListedErrors && errors_.any_malformed()) {
      errors_.Add({{}, {}, {}, true});  // only counted: the list is full
    } else {
      errors_.Malformed(std::move(pointer), std::move(message));
    }
  }
  [[nodiscard]] std::string RowPointer() const { return "/samples/rows/" + std::to_string(row_); }

  void BeginRow() {
    if (!buffering_) table_.rows.emplace_back();
    column_ = 0;
  }
  void EndRow(bool bad) {
    if (buffering_) {
      row_arity_.push_back(bad ? kBadRow : column_);
    } else if (!bad) {
      CheckArity(row_, column_);
    }
    ++row_;
  }

  bool TooManyRows() {
    return Refuse("/samples/rows/" + std::to_string(row_),
                  "There are more than " + std::to_string(max_rows_) +
                      " sample rows (at most one per 10 bytes of body, " +
                      std::to_string(kMaxSampleRows) + " in all).");
  }

  bool RowsStartContainer(bool is_array) {
    if (skip_ > 0) {
      if (static_cast<std::size_t>(++skip_) + stack_.size() + 1 > kMaxJsonDepth) return TooDeep();
    } else if (row_depth_ == 0) {
      if (row_ >= max_rows_) return TooManyRows();
      BeginRow();
      if (is_array) {
        row_depth_ = 1;
      } else {
        Bad(RowPointer(), "A row must be an array of numbers, not an object.");
        skip_ = 1;
      }
    } else {
      Bad(internal::CellPointer(row_, column_),
          std::string("A cell must be a number, not ") + (is_array ? "an array." : "an object."));
      ++column_;
      skip_ = 1;
    }
    return true;
  }
  bool RowsEndContainer() {
    if (skip_ > 0) {
      if (--skip_ == 0 && row_depth_ == 0) EndRow(true);
    } else if (row_depth_ == 1) {
      row_depth_ = 0;
      EndRow(false);
    } else {
      in_rows_ = false;  // the end of samples.rows
    }
    return true;
  }
  bool RowsScalar(double value, bool integral, const char* not_a_number) {
    if (skip_ > 0) return true;
    if (row_depth_ == 0) {
      if (row_ >= max_rows_) return TooManyRows();
      BeginRow();
      Bad(RowPointer(), std::string("A row must be an array of numbers, not ") +
                            (not_a_number != nullptr ? not_a_number : "a number") + ".");
      EndRow(true);
      return true;
    }
    if (not_a_number != nullptr) {
      Bad(internal::CellPointer(row_, column_),
          std::string("A cell must be a number, not ") + not_a_number + ".");
    } else if (column_ >= kMaxColumns) {
      Bad(RowPointer(), "A row has more than " + std::to_string(kMaxColumns) + " values.");
      return false;
    } else if (buffering_) {
      if (cells_.size() >= max_cells_) {
        return Refuse(RowPointer(), "samples.rows come before samples.columns and hold more than " +
                                        std::to_string(max_cells_) +
                                        " numbers; send columns first.");
      }
      if (cells_.empty()) cells_.reserve(max_cells_);
      if (row_ < std::numeric_limits<std::uint32_t>::max() &&
          column_ < std::numeric_limits<std::uint32_t>::max()) {
        cells_.push_back({value, static_cast<std::uint32_t>(row_),
                          static_cast<std::uint16_t>(column_), integral});
      }
    } else {
      Apply(row_, column_, value, integral);
    }
    ++column_;
    return true;
  }

  void CheckArity(std::size_t row, std::size_t arity) {
    if (arity != kBadRow && arity != map_.roles.size()) {
      Bad("/samples/rows/" + std::to_string(row),
          "The row has " + std::to_string(arity) + " values but there are " +
              std::to_string(map_.roles.size()) + " columns.");
    }
  }

  void Apply(std::size_t row, std::size_t column, double value, bool integral) {
    if (column >= map_.roles.size() || row >= table_.rows.size()) return;
    Sample& s = table_.rows[row];
    switch (map_.roles[column]) {
      case Column::kSegment:
        if (!integral) {
          Bad(internal::CellPointer(row, column), "A segment id must be an integer.");
        } else if (value < 0.0 || value > kMaxId) {
          errors_.Unusable(internal::CellPointer(row, column),
                           "A segment id must lie in [0, 2147483647].");
        } else {
          s.segment = static_cast<int>(value);
        }
        break;
      default:
        internal::SetRowValue(table_, row, s, map_.roles[column], value);
        break;
    }
  }

  magcal::SampleTable& table_;
  ErrorCollector& errors_;
  std::size_t max_rows_;
  std::size_t max_values_;
  std::size_t max_cells_;
  json root_;
  json* last_ = nullptr;
  json* object_element_ = nullptr;
  std::vector<Level> stack_;
  bool rows_seen_ = false;
  bool in_rows_ = false;
  bool buffering_ = false;
  bool columns_mapped_ = false;
  internal::ColumnMap map_;
  int row_depth_ = 0;
  int skip_ = 0;
  std::size_t row_ = 0;
  std::size_t column_ = 0;
  std::vector<Cell> cells_;
  std::vector<std::size_t> row_arity_;
  std::size_t values_ = 0;  ///< DOM values outside samples.rows
};

}  // namespace magcal::wire::json_sax
