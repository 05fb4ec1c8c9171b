#pragma once
// The rows of the station tables (storage/migrations/0004_stations.sql and
// 0005_station_run_ordinals.sql), shared by the SQLite and PostgreSQL stores: the monitored
// values' text form, the row readers and the series queries.

#include <charconv>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/common/error.h"
#include "magcal/store/records.h"

namespace magcal::storage::rows {

/// Upper bounds of what a station query may ask for (bounded memory per request).
inline constexpr int kMaxStationRuns = 100000;
inline constexpr int kMaxStationEvents = 10000;
inline constexpr int kMaxStations = 1000;

#define MAGCAL_STATION_RUN_COLUMNS \
  "calibration_id, serial, created_us, kind, quality_passed, monitored"
#define MAGCAL_CHECK_STANDARD_COLUMNS "station_id, serial, interval_s, registered_by, created_us"
#define MAGCAL_STATION_EVENT_COLUMNS "seq, station_id, kind, text, who, at_us, created_us"

// The quality-passed runs of a series (`station` and `serial` are the dialect's placeholders),
// served newest first by station_runs_by_kind and station_runs_by_serial; the ordinal of the
// newest one, and a series' runs after a time as the newest ordinal minus the last at or
// before it (created_us strictly increases in commit order: `Assign` in both stores).
#define MAGCAL_PRODUCTION_SERIES(station)                               \
  "SELECT series_ordinal FROM station_runs WHERE station_id = " station \
  " AND kind = 'production' AND quality_passed = TRUE"
#define MAGCAL_STANDARD_SERIES(station, serial)                         \
  "SELECT series_ordinal FROM station_runs WHERE station_id = " station \
  " AND kind = 'check_standard' AND serial = " serial " AND quality_passed = TRUE"
#define MAGCAL_SERIES_NEWEST(series) series " ORDER BY created_us DESC LIMIT 1"
#define MAGCAL_SERIES_COUNT_AFTER(series, time)                                \
  "SELECT coalesce((" MAGCAL_SERIES_NEWEST(series) "), 0) - coalesce((" series \
                                                   " AND created_us <= " time  \
                                                   " ORDER BY created_us DESC LIMIT 1), 0)"

/// The control series a run or a count query belongs to (migrations 0005_station_run_ordinals
/// .sql, postgresql/0004): the production series is a station's production runs, a check
/// standard's series its serial's runs at that station. Their quality-passed runs carry their
/// place in the series (`series_ordinal`), so a series is counted by two lookups; a query of
/// another shape (every check standard together, one serial's production runs) is counted.
enum class SeriesShape { kProduction, kCheckStandard, kCounted };

inline SeriesShape ShapeOf(store::StationRunKind kind, std::string_view serial) {
  if (kind == store::StationRunKind::kProduction) {
    return serial.empty() ? SeriesShape::kProduction : SeriesShape::kCounted;
  }
  return serial.empty() ? SeriesShape::kCounted : SeriesShape::kCheckStandard;
}

/// "quantity=value;…" with values as %.17g (exact round trip); names have no '=' or ';'.
inline std::string EncodeMonitored(const std::vector<store::MonitoredValue>& values) {
  std::string out;
  char buf[40];
  for (const auto& v : values) {
    if (v.quantity.empty() || v.quantity.find_first_of("=;") != std::string::npos) {
      throw Error(ErrorKind::kInvalidArgument,
                  "monitored quantity names must be non-empty without '=' or ';'");
    }
    if (!out.empty()) out += ';';
    out += v.quantity;
    out += '=';
    const int n = std::snprintf(buf, sizeof buf, "%.17g", v.value);
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out;
}

/// The values of `text`; with `only` non-empty, just the quantities it names.
inline std::vector<store::MonitoredValue> DecodeMonitored(
    std::string_view text, const std::vector<std::string>& only = {}) {
  std::vector<store::MonitoredValue> out;
  const auto wanted = [&only](std::string_view name) {
    if (only.empty()) return true;
    for (const auto& q : only)
      if (q == name) return true;
    return false;
  };
  while (!text.empty()) {
    const std::size_t end = std::min(text.find(';'), text.size());
    const std::string_view item = text.substr(0, end);
    const std::size_t eq = item.find('=');
    if (eq != std::string_view::npos && wanted(item.substr(0, eq))) {
      store::MonitoredValue v;
      v.quantity = std::string(item.substr(0, eq));
      const std::string_view num = item.substr(eq + 1);
      std::from_chars(num.data(), num.data() + num.size(), v.value);
      out.push_back(std::move(v));
    }
    text.remove_prefix(std::min(end + 1, text.size()));
  }
  return out;
}

inline store::StationRunKind RunKindFromText(std::string_view s) {
  return s == "check_standard" ? store::StationRunKind::kCheckStandard
                               : store::StationRunKind::kProduction;
}

inline store::StationEventKind EventKindFromText(std::string_view s) {
  if (s == "rebaseline") return store::StationEventKind::kRebaseline;
  if (s == "status") return store::StationEventKind::kStatus;
  return store::StationEventKind::kAction;
}

template <typename Row>
store::StationRun ReadStationRun(const Row& row, bool quality_passed,
                                 const std::vector<std::string>& only = {}) {
  store::StationRun r;
  r.calibration_id = row.Text(0);
  r.serial = row.Text(1);
  r.created_at = store::FromUnixMicros(row.Int(2));
  r.kind = RunKindFromText(row.Text(3));
  r.quality_passed = quality_passed;
  r.values = DecodeMonitored(row.Text(5), only);
  return r;
}

/// 409 naming both: the serial is a check standard of that station already.
inline Error CheckStandardConflict(const store::CheckStandard& c) {
  return Error(ErrorKind::kConflict, "Serial '" + c.serial +
                                         "' is registered as a check standard of station '" +
                                         c.station_id + "' already.");
}

/// The event as it will be stored, before the store assigns seq and created_at.
inline store::StationEvent EventOf(const store::NewStationEvent& e) {
  store::StationEvent out;
  out.station_id = e.station_id;
  out.kind = e.kind;
  out.text = e.text;
  out.who = e.who;
  out.at = e.at;
  return out;
}

template <typename Row>
store::CheckStandard ReadCheckStandard(const Row& row) {
  store::CheckStandard c;
  c.station_id = row.Text(0);
  c.serial = row.Text(1);
  c.interval_s = row.Int(2);
  c.registered_by = row.Text(3);
  c.created_at = store::FromUnixMicros(row.Int(4));
  return c;
}

template <typename Row>
store::StationEvent ReadStationEvent(const Row& row) {
  store::StationEvent e;
  e.seq = row.Int(0);
  e.station_id = row.Text(1);
  e.kind = EventKindFromText(row.Text(2));
  e.text = row.Text(3);
  e.who = row.Text(4);
  e.at = store::FromUnixMicros(row.Int(5));
  e.created_at = store::FromUnixMicros(row.Int(6));
  return e;
}

/// kInvalidArgument for a query out of bounds (a limit, an empty station id).
inline void CheckStationQuery(std::string_view station_id, int limit, int max) {
  if (station_id.empty() || station_id.size() > 200) {
    throw Error(ErrorKind::kInvalidArgument, "a station id must have 1 to 200 characters");
  }
  if (limit < 1 || limit > max) {
    throw Error(ErrorKind::kInvalidArgument,
                "a station query limit must be in 1 ... " + std::to_string(max));
  }
}

}  // namespace magcal::storage::rows
