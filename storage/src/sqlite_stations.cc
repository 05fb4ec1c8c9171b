// SqliteStore: stations, check standards, station events and the runs of a station's history
// (docs/spec/model.md §16; storage/migrations/0004_stations.sql).

#include <mutex>
#include <string>

#include "magcal/storage/sqlite_store.h"
#include "reader_lease.h"
#include "sqlite_connection.h"
#include "station_rows.h"

namespace magcal::storage {
namespace {

constexpr const char* kInsertCheckStandard =
    "INSERT INTO check_standards (" MAGCAL_CHECK_STANDARD_COLUMNS
    ") VALUES (?1, ?2, ?3, ?4, ?5) ON CONFLICT (station_id, serial) DO NOTHING";
constexpr const char* kListCheckStandards = "SELECT " MAGCAL_CHECK_STANDARD_COLUMNS
                                            " FROM check_standards WHERE station_id = ?1 "
                                            "ORDER BY created_us, serial";
constexpr const char* kInsertEvent =
    "INSERT INTO station_events (station_id, kind, text, who, at_us, created_us) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6)";
constexpr const char* kListEvents = "SELECT " MAGCAL_STATION_EVENT_COLUMNS
                                    " FROM station_events WHERE station_id = ?1 "
                                    "AND (?2 = '' OR kind = ?2) ORDER BY seq DESC LIMIT ?3";
constexpr const char* kRunsOldest =
    "SELECT " MAGCAL_STATION_RUN_COLUMNS
    " FROM station_runs WHERE station_id = ?1 AND kind = ?2 AND (?3 = '' OR serial = ?3) "
    "AND quality_passed = 1 AND created_us > ?4 ORDER BY created_us LIMIT ?5";
constexpr const char* kRunsNewest =
    "SELECT " MAGCAL_STATION_RUN_COLUMNS
    " FROM station_runs WHERE station_id = ?1 AND kind = ?2 AND (?3 = '' OR serial = ?3) "
    "AND quality_passed = 1 AND created_us > ?4 ORDER BY created_us DESC LIMIT ?5";
constexpr const char* kCountProductionSeries =
    MAGCAL_SERIES_COUNT_AFTER(MAGCAL_PRODUCTION_SERIES("?1"), "?3");
constexpr const char* kCountStandardSeries =
    MAGCAL_SERIES_COUNT_AFTER(MAGCAL_STANDARD_SERIES("?1", "?2"), "?3");
constexpr const char* kCountRuns =
    "SELECT count(*) FROM station_runs WHERE station_id = ?1 AND kind = ?2 AND (?3 = '' OR "
    "serial = ?3) AND quality_passed = 1 AND created_us > ?4";
// A station exists when a run, a key or a check standard names it.
constexpr const char* kStationIds =
    "SELECT station_id FROM station_runs WHERE station_id <> '' "
    "UNION SELECT station_id FROM check_standards "
    "UNION SELECT station_id FROM api_keys WHERE station_id IS NOT NULL "
    "ORDER BY 1 LIMIT ?1";
constexpr const char* kStationRunCount =
    "SELECT count(*), max(created_us) FROM station_runs WHERE station_id = ?1";
constexpr const char* kStationNamed =
    "SELECT 1 FROM check_standards WHERE station_id = ?1 "
    "UNION ALL SELECT 1 FROM api_keys WHERE station_id = ?1 LIMIT 1";

std::int64_t NextEventTime(Connection& w) {
  std::int64_t now = store::ToUnixMicros(store::Now());
  Statement st = w.Prepare("SELECT max(created_us) FROM station_events");
  if (st.Step() && !st.IsNull(0)) now = std::max(now, st.Int(0) + 1);
  return now;
}

std::optional<store::StationSummary> Summary(Connection& c, std::string_view id) {
  store::StationSummary s;
  s.id = std::string(id);
  {
    Statement st = c.Prepare(kStationRunCount);
    st.BindText(1, id);
    if (st.Step()) {
      s.runs = st.Int(0);
      if (!st.IsNull(1)) s.last_run = store::FromUnixMicros(st.Int(1));
    }
  }
  if (s.runs == 0) {
    Statement st = c.Prepare(kStationNamed);
    st.BindText(1, id);
    if (!st.Step()) return std::nullopt;
  }
  return s;
}

}  // namespace

store::CheckStandard SqliteStore::AddCheckStandard(const store::CheckStandard& standard) {
  rows::CheckStationQuery(standard.station_id, 1, 1);
  ValidateSerial(standard.serial);
  store::CheckStandard out = standard;
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Transaction tx(*writer_, Transaction::Mode::kImmediate);
  out.created_at = store::Now();
  writer_->Prepare(kInsertCheckStandard)
      .BindText(1, out.station_id)
      .BindText(2, out.serial)
      .Bind(3, out.interval_s)
      .BindText(4, out.registered_by)
      .Bind(5, store::ToUnixMicros(out.created_at))
      .Run();
  if (sqlite3_changes(writer_->handle()) == 0) {
    throw rows::CheckStandardConflict(out);
  }
  tx.Commit();
  return out;
}

std::vector<store::CheckStandard> SqliteStore::ListCheckStandards(std::string_view station_id) {
  ReaderLease c(*this);
  Statement st = c->Prepare(kListCheckStandards);
  st.BindText(1, station_id);
  std::vector<store::CheckStandard> out;
  while (st.Step() && out.size() < static_cast<std::size_t>(rows::kMaxStations))
    out.push_back(rows::ReadCheckStandard(StatementRow{st}));
  return out;
}

store::StationEvent SqliteStore::AddStationEvent(const store::NewStationEvent& event) {
  rows::CheckStationQuery(event.station_id, 1, 1);
  store::StationEvent out = rows::EventOf(event);
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Transaction tx(*writer_, Transaction::Mode::kImmediate);
  const std::int64_t now = NextEventTime(*writer_);
  writer_->Prepare(kInsertEvent)
      .BindText(1, out.station_id)
      .BindText(2, store::WireName(out.kind))
      .BindText(3, out.text)
      .BindText(4, out.who)
      .Bind(5, store::ToUnixMicros(out.at))
      .Bind(6, now)
      .Run();
  out.seq = sqlite3_last_insert_rowid(writer_->handle());
  out.created_at = store::FromUnixMicros(now);
  tx.Commit();
  return out;
}

std::vector<store::StationEvent> SqliteStore::ListStationEvents(
    std::string_view station_id, std::optional<store::StationEventKind> kind, int limit) {
  rows::CheckStationQuery(station_id, limit, rows::kMaxStationEvents);
  ReaderLease c(*this);
  Statement st = c->Prepare(kListEvents);
  st.BindText(1, station_id).BindText(2, kind ? store::WireName(*kind) : "");
  st.Bind(3, std::int64_t{limit});
  std::vector<store::StationEvent> out;
  while (st.Step()) out.push_back(rows::ReadStationEvent(StatementRow{st}));
  return out;
}

std::vector<store::StationRun> SqliteStore::ListStationRuns(const store::StationRunQuery& q) {
  rows::CheckStationQuery(q.station_id, q.limit, rows::kMaxStationRuns);
  ReaderLease c(*this);
  Statement st = c->Prepare(q.newest_first ? kRunsNewest : kRunsOldest);
  st.BindText(1, q.station_id).BindText(2, store::WireName(q.kind)).BindText(3, q.serial);
  st.Bind(4, q.after ? store::ToUnixMicros(*q.after) : std::int64_t{-1});
  st.Bind(5, std::int64_t{q.limit});
  std::vector<store::StationRun> out;
  while (st.Step())
    out.push_back(rows::ReadStationRun(StatementRow{st}, st.Int(4) != 0, q.quantities));
  return out;
}

std::int64_t SqliteStore::CountStationRuns(const store::StationRunQuery& q) {
  rows::CheckStationQuery(q.station_id, 1, 1);
  ReaderLease c(*this);
  const std::int64_t after = q.after ? store::ToUnixMicros(*q.after) : std::int64_t{-1};
  const rows::SeriesShape shape = rows::ShapeOf(q.kind, q.serial);
  if (shape == rows::SeriesShape::kCounted) {
    Statement st = c->Prepare(kCountRuns);
    st.BindText(1, q.station_id).BindText(2, store::WireName(q.kind)).BindText(3, q.serial);
    st.Bind(4, after);
    return st.Step() ? st.Int(0) : 0;
  }
  const bool production = shape == rows::SeriesShape::kProduction;
  Statement st = c->Prepare(production ? kCountProductionSeries : kCountStandardSeries);
  st.BindText(1, q.station_id);
  if (!production) st.BindText(2, q.serial);
  st.Bind(3, after);
  return st.Step() ? st.Int(0) : 0;
}

std::optional<store::StationSummary> SqliteStore::FindStation(std::string_view station_id) {
  if (station_id.empty()) return std::nullopt;
  ReaderLease c(*this);
  return Summary(*c, station_id);
}

std::vector<store::StationSummary> SqliteStore::ListStations() {
  ReaderLease c(*this);
  std::vector<std::string> ids;
  {
    Statement st = c->Prepare(kStationIds);
    st.Bind(1, std::int64_t{rows::kMaxStations});
    while (st.Step()) ids.push_back(st.Text(0));
  }
  std::vector<store::StationSummary> out;
  for (const std::string& id : ids) {
    if (auto s = Summary(*c, id)) out.push_back(std::move(*s));
  }
  return out;
}

}  // namespace magcal::storage
