// JSON body of a calibration submission. One SAX pass over the whole body:
// `samples.rows` goes straight into the SampleTable (a DOM of the 2.7 million
// numbers of a full repetition costs 16 bytes per number plus a heap vector
// per row, several times the body, over the 8x-body memory target); everything
// else, a few hundred bytes, is built as a small nlohmann DOM and checked after.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

#include "request_internal.h"

namespace magcal::wire {
namespace {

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
        max_cells_(std::min(kMaxBufferedCells, body_size / 3 + 64)) {}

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
    if (!buffering_) table_.rows.reserve(max_rows_);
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
        internal::SetSampleValue(s, map_.roles[column], value);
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

// ------------------------------------------------------------ DOM checks

const char* TypeName(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    default:
      return "a number";
  }
}

class Reader {
 public:
  explicit Reader(ErrorCollector& errors) : errors_(errors) {}

  /// The object at `pointer`, checking that it has only `allowed` members.
  bool Object(const json& v, const std::string& pointer,
              std::initializer_list<std::string_view> allowed) {
    if (!v.is_object()) {
      errors_.Malformed(pointer, std::string("Must be an object, not ") + TypeName(v) + ".");
      return false;
    }
    for (const auto& [k, unused] : v.items()) {
      bool known = false;
      for (auto a : allowed) known = known || a == k;
      if (!known) {
        errors_.Malformed(pointer + "/" + EscapePointerToken(k), "Unknown member \"" + k + "\".");
      }
    }
    return true;
  }
  const json* Find(const json& obj, const std::string& pointer, const char* name, bool required) {
    const auto it = obj.find(name);
    if (it == obj.end()) {
      if (required) {
        errors_.Malformed(pointer, std::string("The member \"") + name + "\" is required.");
      }
      return nullptr;
    }
    return &*it;
  }
  std::optional<double> Number(const json& obj, const std::string& pointer, const char* name,
                               bool required) {
    const json* v = Find(obj, pointer, name, required);
    if (v == nullptr) return std::nullopt;
    if (!v->is_number()) {
      errors_.Malformed(pointer + "/" + name,
                        std::string("Must be a number, not ") + TypeName(*v) + ".");
      return std::nullopt;
    }
    return v->get<double>();
  }
  std::optional<std::string> String(const json& obj, const std::string& pointer, const char* name,
                                    bool required) {
    const json* v = Find(obj, pointer, name, required);
    if (v == nullptr) return std::nullopt;
    if (!v->is_string()) {
      errors_.Malformed(pointer + "/" + name,
                        std::string("Must be a string, not ") + TypeName(*v) + ".");
      return std::nullopt;
    }
    return v->get<std::string>();
  }

 private:
  ErrorCollector& errors_;
};

void ReadSegments(const json& root, Reader& read, CalibrationRequest& request,
                  ErrorCollector& errors) {
  const json* segments = read.Find(root, "", "segments", true);
  if (segments == nullptr) return;
  if (!segments->is_array()) {
    errors.Malformed("/segments",
                     std::string("Must be an array of segments, not ") + TypeName(*segments) + ".");
    return;
  }
  for (std::size_t i = 0; i < segments->size(); ++i) {
    const std::string p = "/segments/" + std::to_string(i);
    const json& s = (*segments)[i];
    if (!read.Object(s, p, {"id", "kind", "role"})) continue;
    Segment segment;
    bool ok = true;
    if (const json* id = read.Find(s, p, "id", true); id != nullptr) {
      if (!id->is_number_integer()) {
        errors.Malformed(p + "/id", std::string("A segment id must be an integer, not ") +
                                        (id->is_number() ? "a fraction" : TypeName(*id)) + ".");
        ok = false;
      } else if (id->is_number_unsigned()
                     ? id->get<std::uint64_t>() > static_cast<std::uint64_t>(kMaxId)
                     : id->get<std::int64_t>() < 0) {
        errors.Unusable(p + "/id", "A segment id must lie in [0, 2147483647].");
        ok = false;
      } else {
        segment.id = id->get<int>();
      }
    } else {
      ok = false;
    }
    if (auto kind = read.String(s, p, "kind", true)) {
      if (auto k = ParseSegmentKind(*kind)) {
        segment.kind = *k;
      } else {
        errors.Unusable(p + "/kind", "Unknown segment kind \"" + *kind +
                                         "\"; use roll_sweep, yaw_sweep, pitch_sweep or static.");
        ok = false;
      }
    } else {
      ok = false;
    }
    if (auto role = read.String(s, p, "role", false)) {
      if (auto r = ParseSegmentRole(*role)) {
        segment.role = *r;
      } else {
        errors.Unusable(p + "/role",
                        "Unknown segment role \"" + *role + "\"; use fit or validate.");
        ok = false;
      }
    }
    // Keep a placeholder for bad entries so indices of later checks stay right.
    (void)ok;
    request.table.segments.push_back(segment);
  }
}

void ReadHead(const json& root, CalibrationRequest& request, ErrorCollector& errors) {
  Reader read(errors);
  if (!read.Object(root, "",
                   {"station_id", "site", "reference", "turntable", "method", "output_unit",
                    "segments", "samples", "gates", "sensor_axes"})) {
    return;
  }
  if (auto station = read.String(root, "", "station_id", false)) {
    request.station_id = *station;  // checked by CheckRequest, as for CSV
  }
  if (const json* site = read.Find(root, "", "site", true);
      site != nullptr &&
      read.Object(*site, "/site", {"latitude_deg", "longitude_deg", "altitude_m", "date"})) {
    if (auto v = read.Number(*site, "/site", "latitude_deg", true)) request.site.latitude_deg = *v;
    if (auto v = read.Number(*site, "/site", "longitude_deg", true))
      request.site.longitude_deg = *v;
    if (auto v = read.Number(*site, "/site", "altitude_m", false)) request.site.altitude_m = *v;
    if (auto v = read.String(*site, "/site", "date", true)) request.site.date = *v;
  }
  if (const json* ref = read.Find(root, "", "reference", false);
      ref != nullptr && read.Object(*ref, "/reference",
                                    {"model", "total_nT", "inclination_deg", "declination_deg"})) {
    request.reference = {};
    request.reference.model = read.String(*ref, "/reference", "model", false);
    request.reference.total_nT = read.Number(*ref, "/reference", "total_nT", false);
    request.reference.inclination_deg = read.Number(*ref, "/reference", "inclination_deg", false);
    request.reference.declination_deg = read.Number(*ref, "/reference", "declination_deg", false);
  }
  if (const json* tt = read.Find(root, "", "turntable", false);
      tt != nullptr && read.Object(*tt, "/turntable", {"yaw_zero", "angle_sigma_deg"})) {
    if (auto v = read.Number(*tt, "/turntable", "angle_sigma_deg", false)) {
      if (std::isfinite(*v) && *v >= 0.0 && *v <= 5.0) {
        request.angle_sigma_deg = *v;
      } else {
        errors.Unusable("/turntable/angle_sigma_deg",
                        "turntable.angle_sigma_deg must be the turntable's angle error (1 sigma) "
                        "in degrees, from 0 to 5.");
      }
    }
    if (auto v = read.String(*tt, "/turntable", "yaw_zero", false)) {
      if (auto y = ParseYawZero(*v)) {
        request.yaw_zero = *y;
      } else {
        errors.Unusable("/turntable/yaw_zero",
                        "Unknown yaw_zero \"" + *v + "\"; use magnetic_north or geographic_north.");
      }
    }
  }
  if (auto v = read.String(root, "", "sensor_axes", false)) {
    if (*v == "right_handed" || *v == "left_handed") {
      request.right_handed_axes = *v == "right_handed";
    } else {
      errors.Unusable("/sensor_axes",
                      "Unknown sensor_axes \"" + *v + "\"; use right_handed or left_handed.");
    }
  }
  if (auto v = read.String(root, "", "method", false)) request.method = *v;
  if (auto v = read.String(root, "", "output_unit", false)) request.output_unit = *v;
  if (const json* gates = read.Find(root, "", "gates", false); gates != nullptr) {
    if (!gates->is_object()) {
      errors.Malformed("/gates", "gates must be an object of gate name -> limit.");
    } else {
      for (const auto& [name, limit] : gates->items()) {
        if (!limit.is_number()) {
          errors.Malformed(
              "/gates/" + EscapePointerToken(name),
              std::string("A gate limit must be a number, not ") + TypeName(limit) + ".");
        } else {
          request.gate_overrides[name] = limit.get<double>();
        }
      }
    }
  }
  ReadSegments(root, read, request, errors);
}

}  // namespace

namespace {
CalibrationRequest ParseJson(std::string_view body, bool samples_only) {
  CalibrationRequest request;
  ErrorCollector errors;
  RequestSax sax(request.table, errors, body.size());
  const bool parsed = nlohmann::json::sax_parse(body.begin(), body.end(), &sax);
  if (!parsed) {
    errors.ThrowIfAny();  // a syntax error: the rest of the document is unknown
    throw ValidationError({{"", "The body is not valid JSON.", {}, true}}, 0);
  }
  sax.Finish();
  const json& root = sax.root();
  if (samples_only) {
    Reader read(errors);
    if (root.is_object() && root.contains("segments")) ReadSegments(root, read, request, errors);
  } else {
    ReadHead(root, request, errors);
  }
  bool rows_ok = false;
  if (root.is_object()) {
    const auto samples = root.find("samples");
    if (samples == root.end()) {
      errors.Malformed("", "The member \"samples\" is required.");
    } else if (!samples->is_object()) {
      errors.Malformed("/samples",
                       std::string("Must be an object, not ") + TypeName(*samples) + ".");
    } else {
      Reader read(errors);
      read.Object(*samples, "/samples", {"columns", "rows"});
      if (!sax.rows_seen()) {
        if (samples->contains("rows")) {
          errors.Malformed("/samples/rows", std::string("Must be an array of rows, not ") +
                                                TypeName((*samples)["rows"]) + ".");
        } else {
          errors.Malformed("/samples", "The member \"rows\" is required.");
        }
      }
      rows_ok = sax.rows_seen() && sax.columns().complete;
    }
  }
  internal::CommonLocs locs;
  locs.station_id.pointer = "/station_id";
  locs.site_latitude.pointer = "/site/latitude_deg";
  locs.site_longitude.pointer = "/site/longitude_deg";
  locs.site_altitude.pointer = "/site/altitude_m";
  locs.site_date.pointer = "/site/date";
  locs.reference.pointer = "/reference";
  locs.method.pointer = "/method";
  locs.output_unit.pointer = "/output_unit";
  locs.yaw_zero.pointer = "/turntable/yaw_zero";
  locs.gates.pointer = "/gates";
  locs.segments.pointer = "/segments";
  locs.segments_are_json = true;
  if (root.is_object() && !samples_only) internal::CheckRequest(request, locs, rows_ok, errors);
  errors.ThrowIfAny();
  return request;
}
}  // namespace

CalibrationRequest ParseCalibrationJson(std::string_view body) { return ParseJson(body, false); }

namespace internal {
magcal::SampleTable ParseJsonSamplesOnly(std::string_view body) {
  return ParseJson(body, true).table;
}
}  // namespace internal

}  // namespace magcal::wire
