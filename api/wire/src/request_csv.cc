// CSV body of a calibration submission (format in calibration_request.h).
// A single forward scan over the text with std::from_chars; no copies of cells.

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "request_internal.h"

namespace magcal::wire {
namespace {

using internal::Column;

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

/// Splits `line` at commas into `cells` (views into the line).
void Split(std::string_view line, std::vector<std::string_view>& cells) {
  cells.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      cells.push_back(Trim(line.substr(start)));
      return;
    }
    cells.push_back(Trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

/// Reads lines one at a time; tracks the 1-based line number.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 byte order mark
  }
  /// The next non-blank line, or false at the end.
  bool Next(std::string_view& line) {
    while (pos_ < text_.size()) {
      const std::size_t nl = text_.find('\n', pos_);
      const std::size_t end = nl == std::string_view::npos ? text_.size() : nl;
      line = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++number_;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line.find_first_not_of(" \t") != std::string_view::npos) return true;
    }
    return false;
  }
  [[nodiscard]] std::size_t number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

struct CsvSegments {
  bool has_kind = false;
  std::vector<Segment> segments;  ///< from the kind/role columns, in order of first use
};

void Bad(ErrorCollector& errors, std::string pointer, std::string message, bool malformed) {
  if (errors.count() >= kMaxListedErrors && (!malformed || errors.any_malformed())) {
    errors.Add({{}, {}, {}, malformed});  // only counted: the list is full
  } else {
    errors.Add({std::move(pointer), std::move(message), {}, malformed});
  }
}

/// What the kind, role and segment cells of one row said.
struct RowSegment {
  std::optional<SegmentKind> kind;
  std::optional<SegmentRole> role;
  bool segment_ok = false;
};

/// Parses the cells of one data row into `s`; every bad cell is reported with its pointer.
RowSegment ParseRow(const std::vector<std::string_view>& cells, const internal::ColumnMap& map,
                    std::size_t row, const std::string& where, Sample& s, ErrorCollector& errors) {
  RowSegment out;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const std::string_view cell = cells[c];
    const Column col = map.roles[c];
    if (col == Column::kIgnored) continue;
    if (col == Column::kKind || col == Column::kRole) {
      if (col == Column::kKind) {
        out.kind = ParseSegmentKind(cell);
        if (!out.kind) {
          Bad(errors, internal::CellPointer(row, c),
              "Unknown segment kind \"" + std::string(cell) +
                  "\"; use roll_sweep, yaw_sweep, pitch_sweep or static" + where + ".",
              false);
        }
      } else {
        out.role = cell.empty() ? std::optional(SegmentRole::kFit) : ParseSegmentRole(cell);
        if (!out.role) {
          Bad(errors, internal::CellPointer(row, c),
              "Unknown segment role \"" + std::string(cell) + "\"; use fit or validate" + where +
                  ".",
              false);
        }
      }
      continue;
    }
    if (col == Column::kSegment) {
      long long id = 0;
      if (!internal::ParseInt(cell, id)) {
        Bad(errors, internal::CellPointer(row, c),
            "A segment id must be an integer, not \"" + std::string(cell) + "\"" + where + ".",
            true);
      } else if (id < 0 || id > std::numeric_limits<int>::max()) {
        Bad(errors, internal::CellPointer(row, c),
            "A segment id must lie in [0, 2147483647]" + where + ".", false);
      } else {
        s.segment = static_cast<int>(id);
        out.segment_ok = true;
      }
      continue;
    }
    double value = 0.0;
    bool out_of_range = false;
    if (!internal::ParseDouble(cell, value, out_of_range)) {
      Bad(errors, internal::CellPointer(row, c),
          "A cell must be a number, not \"" + std::string(cell.substr(0, 40)) + "\"" + where + ".",
          true);
      continue;
    }
    if (out_of_range || !std::isfinite(value)) {
      Bad(errors, internal::CellPointer(row, c),
          "The value \"" + std::string(cell.substr(0, 40)) + "\" is not a finite double" + where +
              ".",
          false);
      continue;
    }
    internal::SetSampleValue(s, col, value);
  }
  return out;
}

/// Records the row's segment (kind and role columns), or reports that it contradicts
/// what earlier rows said of the same segment.
void NoteSegment(const Sample& s, const RowSegment& seg, std::size_t row, const std::string& where,
                 std::unordered_map<int, std::size_t>& segment_index, CsvSegments& from_columns,
                 ErrorCollector& errors) {
  const SegmentRole r = seg.role.value_or(SegmentRole::kFit);
  const auto [it, fresh] = segment_index.emplace(s.segment, from_columns.segments.size());
  if (fresh) {
    from_columns.segments.push_back({s.segment, *seg.kind, r});
  } else {
    const Segment& first = from_columns.segments[it->second];
    if (first.kind != *seg.kind || first.role != r) {
      Bad(errors, "/samples/rows/" + std::to_string(row),
          "Segment " + std::to_string(s.segment) + " is " + std::string(ToString(first.kind)) +
              "/" + std::string(ToString(first.role)) + " on earlier rows but " +
              std::string(ToString(*seg.kind)) + "/" + std::string(ToString(r)) + " here" + where +
              ".",
          false);
    }
  }
}

/// Parses the table (header and rows) into `table`; returns the column map.
internal::ColumnMap ParseTable(std::string_view body, magcal::SampleTable& table,
                               CsvSegments& from_columns, ErrorCollector& errors) {
  Lines lines(body);
  std::string_view line;
  if (!lines.Next(line)) {
    errors.Malformed("/samples/columns", "The CSV body is empty; it needs a header row.");
    return {};
  }
  // Caps before anything is split or copied: a header of millions of commas must not
  // become millions of column names.
  auto too_long = [&](std::string_view l) {
    if (l.size() <= kMaxCsvLineBytes) return false;
    errors.Malformed("/samples/rows/" + std::to_string(table.rows.size()),
                     "Line " + std::to_string(lines.number()) + " is over " +
                         std::to_string(kMaxCsvLineBytes) + " bytes.");
    return true;
  };
  if (too_long(line)) return {};
  if (static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) >= kMaxColumns) {
    errors.Malformed("/samples/columns",
                     "The CSV header has more than " + std::to_string(kMaxColumns) + " columns.");
    return {};
  }
  std::vector<std::string_view> cells;
  Split(line, cells);
  std::vector<std::string> names(cells.begin(), cells.end());
  internal::ColumnMap map = internal::MapColumns(names, true, "/samples/columns", errors);
  from_columns.has_kind = map.has_kind;
  if (!map.complete) return map;
  table.attitudes_known = map.has_angles;
  // The most rows this body can hold: address space only, touched row by row (no doubling).
  const std::size_t max_rows = MaxRowsFor(body.size(), 8);
  table.rows.reserve(max_rows);
  std::unordered_map<int, std::size_t> segment_index;  // id -> index in from_columns.segments
  std::size_t row = 0;
  while (lines.Next(line)) {
    if (too_long(line)) return map;
    if (row >= max_rows) {
      errors.Malformed("/samples/rows/" + std::to_string(row),
                       "There are more than " + std::to_string(max_rows) +
                           " sample rows (at most one per 8 bytes of body, " +
                           std::to_string(kMaxSampleRows) + " in all).");
      return map;
    }
    if (static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) >= kMaxColumns) {
      Bad(errors, "/samples/rows/" + std::to_string(row),
          "The row has more than " + std::to_string(kMaxColumns) + " values (line " +
              std::to_string(lines.number()) + ").",
          true);
      map.rows_dropped = true;  // never stored: a bad row costs no sample
      ++row;
      continue;
    }
    Split(line, cells);
    const std::string where = " (line " + std::to_string(lines.number()) + ")";
    if (cells.size() != map.roles.size()) {
      Bad(errors, "/samples/rows/" + std::to_string(row),
          "The row has " + std::to_string(cells.size()) + " values but there are " +
              std::to_string(map.roles.size()) + " columns" + where + ".",
          true);
      map.rows_dropped = true;  // never stored: a bad row costs no sample
      ++row;
      continue;
    }
    Sample& s = table.rows.emplace_back();
    const RowSegment seg = ParseRow(cells, map, row, where, s, errors);
    if (map.has_kind && seg.kind && seg.segment_ok) {
      NoteSegment(s, seg, row, where, segment_index, from_columns, errors);
    }
    ++row;
  }
  return map;
}

/// The single value of a query parameter, or nullopt; a repeated parameter is a 400.
std::optional<std::string> Single(const QueryParams& query, const std::string& name,
                                  ErrorCollector& errors) {
  const auto [first, last] = query.equal_range(name);
  if (first == last) return std::nullopt;
  if (std::next(first) != last) {
    errors.Parameter(name, "The query parameter " + name + " is given more than once.", true);
  }
  return first->second;
}

std::optional<double> Number(const QueryParams& query, const std::string& name, bool required,
                             ErrorCollector& errors) {
  const auto text = Single(query, name, errors);
  if (!text) {
    if (required) {
      errors.Parameter(name, "The query parameter " + name + " is required for a CSV body.", true);
    }
    return std::nullopt;
  }
  double value = 0.0;
  bool out_of_range = false;
  if (!internal::ParseDouble(*text, value, out_of_range)) {
    errors.Parameter(name, "Must be a number, not \"" + *text + "\".", true);
    return std::nullopt;
  }
  if (out_of_range || !std::isfinite(value)) {
    errors.Parameter(name, "Must be a finite number, not \"" + *text + "\".", false);
    return std::nullopt;
  }
  return value;
}

void ReadQuery(const QueryParams& query, CalibrationRequest& request, ErrorCollector& errors) {
  if (auto v = Single(query, "station_id", errors)) request.station_id = *v;
  if (auto v = Number(query, "latitude_deg", true, errors)) request.site.latitude_deg = *v;
  if (auto v = Number(query, "longitude_deg", true, errors)) request.site.longitude_deg = *v;
  if (auto v = Number(query, "altitude_m", false, errors)) request.site.altitude_m = *v;
  if (auto v = Single(query, "date", errors)) {
    request.site.date = *v;
  } else {
    errors.Parameter("date", "The query parameter date is required for a CSV body.", true);
  }
  const auto model = Single(query, "model", errors);
  request.reference = {};
  request.reference.total_nT = Number(query, "total_nT", false, errors);
  request.reference.inclination_deg = Number(query, "inclination_deg", false, errors);
  request.reference.declination_deg = Number(query, "declination_deg", false, errors);
  const bool measured = request.reference.inclination_deg || request.reference.declination_deg;
  if (model || !measured) request.reference.model = model.value_or("igrf14");
  if (auto v = Single(query, "yaw_zero", errors)) {
    if (auto y = ParseYawZero(*v)) {
      request.yaw_zero = *y;
    } else {
      errors.Parameter("yaw_zero",
                       "Unknown yaw_zero \"" + *v + "\"; use magnetic_north or geographic_north.",
                       false);
    }
  }
  // turntable.angle_sigma_deg and sensor_axes of a JSON body.
  if (auto v = Number(query, "angle_sigma_deg", false, errors)) {
    if (*v >= 0.0 && *v <= 5.0) {
      request.angle_sigma_deg = *v;
    } else {
      errors.Parameter("angle_sigma_deg",
                       "angle_sigma_deg must be the turntable's angle error (1 sigma) in degrees, "
                       "from 0 to 5.",
                       false);
    }
  }
  if (auto v = Single(query, "sensor_axes", errors)) {
    if (*v == "right_handed" || *v == "left_handed") {
      request.right_handed_axes = *v == "right_handed";
    } else {
      errors.Parameter("sensor_axes",
                       "Unknown sensor_axes \"" + *v + "\"; use right_handed or left_handed.",
                       false);
    }
  }
  if (auto v = Single(query, "method", errors)) request.method = *v;
  if (auto v = Single(query, "output_unit", errors)) request.output_unit = *v;
  for (const auto& [name, value] : query) {
    if (name.rfind("gate.", 0) != 0) continue;
    double limit = 0.0;
    bool out_of_range = false;
    if (!internal::ParseDouble(value, limit, out_of_range)) {
      errors.Parameter(name, "A gate limit must be a number, not \"" + value + "\".", true);
    } else {
      request.gate_overrides[name.substr(5)] = limit;
    }
  }
}

}  // namespace

std::vector<magcal::Segment> ParseSegmentsQuery(std::string_view value) {
  ErrorCollector errors;
  std::vector<magcal::Segment> segments;
  std::size_t start = 0;
  std::size_t index = 0;
  while (start <= value.size()) {
    const std::size_t comma = std::min(value.find(',', start), value.size());
    const std::string_view entry = value.substr(start, comma - start);
    const std::string label =
        "entry " + std::to_string(index) + " (\"" + std::string(entry) + "\")";
    std::vector<std::string_view> parts;
    std::size_t p = 0;
    while (true) {
      const std::size_t colon = entry.find(':', p);
      parts.push_back(entry.substr(p, colon == std::string_view::npos ? entry.npos : colon - p));
      if (colon == std::string_view::npos) break;
      p = colon + 1;
    }
    long long id = 0;
    if (parts.size() < 2 || parts.size() > 3) {
      errors.Parameter("segments",
                       "In " + label +
                           ": write each segment as <id>:<kind>[:<role>], e.g. "
                           "0:roll_sweep:fit,1:yaw_sweep,2:static:validate.",
                       true);
    } else if (!internal::ParseInt(parts[0], id)) {
      errors.Parameter("segments", "In " + label + ": the segment id must be an integer.", true);
    } else if (id < 0 || id > std::numeric_limits<int>::max()) {
      errors.Parameter("segments", "In " + label + ": the segment id must lie in [0, 2147483647].",
                       false);
    } else {
      Segment s;
      s.id = static_cast<int>(id);
      const auto kind = ParseSegmentKind(parts[1]);
      const auto role = parts.size() == 3 ? ParseSegmentRole(parts[2]) : SegmentRole::kFit;
      if (!kind) {
        errors.Parameter("segments",
                         "In " + label + ": unknown segment kind \"" + std::string(parts[1]) +
                             "\"; use roll_sweep, yaw_sweep, pitch_sweep or static.",
                         false);
      }
      if (!role) {
        errors.Parameter("segments",
                         "In " + label + ": unknown segment role \"" + std::string(parts[2]) +
                             "\"; use fit or validate.",
                         false);
      }
      if (kind && role) {
        s.kind = *kind;
        s.role = *role;
        segments.push_back(s);
      }
    }
    start = comma + 1;
    ++index;
  }
  errors.ThrowIfAny();
  return segments;
}

CalibrationRequest ParseCalibrationCsv(std::string_view body, const QueryParams& query) {
  CalibrationRequest request;
  ErrorCollector errors;
  ReadQuery(query, request, errors);
  CsvSegments from_columns;
  const internal::ColumnMap map = ParseTable(body, request.table, from_columns, errors);
  internal::CommonLocs locs;
  locs.station_id.parameter = "station_id";
  locs.site_latitude.parameter = "latitude_deg";
  locs.site_longitude.parameter = "longitude_deg";
  locs.site_altitude.parameter = "altitude_m";
  locs.site_date.parameter = "date";
  locs.reference.parameter = "model";
  locs.method.parameter = "method";
  locs.output_unit.parameter = "output_unit";
  locs.yaw_zero.parameter = "yaw_zero";
  locs.gates.parameter = "gate";
  locs.segments.parameter = "segments";
  locs.segments_are_json = false;
  const auto segments_value = Single(query, "segments", errors);
  bool segments_ok = true;
  if (segments_value && from_columns.has_kind) {
    errors.Parameter(
        "segments", "Give segment kinds either in ?segments= or in a kind column, not both.", true);
    segments_ok = false;
  } else if (segments_value) {
    try {
      request.table.segments = ParseSegmentsQuery(*segments_value);
    } catch (const ValidationError& e) {
      for (const auto& fe : e.errors()) errors.Add(fe);
      segments_ok = false;
    }
  } else if (from_columns.has_kind) {
    request.table.segments = std::move(from_columns.segments);
  } else if (map.complete) {
    errors.Parameter("segments",
                     "A CSV body needs the segment kinds: a ?segments= parameter (e.g. "
                     "segments=0:roll_sweep:fit,1:yaw_sweep:fit) or a kind column.",
                     true);
    segments_ok = false;
  }
  // Rows of the wrong width were not stored: the row checks would count the wrong rows.
  internal::CheckRequest(request, locs, map.complete && segments_ok && !map.rows_dropped, errors);
  errors.ThrowIfAny();
  return request;
}

namespace internal {

magcal::SampleTable ParseCsvSamplesOnly(std::string_view body, bool& has_kind) {
  magcal::SampleTable table;
  ErrorCollector errors;
  CsvSegments from_columns;
  ParseTable(body, table, from_columns, errors);
  errors.ThrowIfAny();
  has_kind = from_columns.has_kind;
  table.segments = std::move(from_columns.segments);
  return table;
}

}  // namespace internal
}  // namespace magcal::wire
