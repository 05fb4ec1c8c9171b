// PostgresStore: stations, check standards, station events and the runs of a station's
// history, as the SQLite store keeps them (postgresql/0003_stations.sql).

#include <string>

#include "postgres_store_internal.h"
#include "station_rows.h"
#include "store_rules.h"

namespace magcal::storage {
namespace {

using pg::Connection;
using pg::Params;
using pg::Result;

constexpr const char* kPgInsertCheckStandard =
    "INSERT INTO check_standards (" MAGCAL_CHECK_STANDARD_COLUMNS
    ") VALUES ($1, $2, $3, $4, $5) ON CONFLICT (station_id, serial) DO NOTHING RETURNING 1";
constexpr const char* kPgListCheckStandards = "SELECT " MAGCAL_CHECK_STANDARD_COLUMNS
                                              " FROM check_standards WHERE station_id = $1 "
                                              "ORDER BY created_us, serial LIMIT 1000";
constexpr const char* kPgLastEventTime = "SELECT max(created_us) FROM station_events";
constexpr const char* kPgInsertEvent =
    "INSERT INTO station_events (station_id, kind, text, who, at_us, created_us) "
    "VALUES ($1, $2, $3, $4, $5, $6) RETURNING seq";
constexpr const char* kPgListEvents = "SELECT " MAGCAL_STATION_EVENT_COLUMNS
                                      " FROM station_events WHERE station_id = $1 "
                                      "AND ($2 = '' OR kind = $2) ORDER BY seq DESC LIMIT $3";
constexpr const char* kPgRunsOldest =
    "SELECT " MAGCAL_STATION_RUN_COLUMNS
    " FROM station_runs WHERE station_id = $1 AND kind = $2 AND ($3 = '' OR serial = $3) "
    "AND quality_passed AND created_us > $4 ORDER BY created_us LIMIT $5";
constexpr const char* kPgRunsNewest =
    "SELECT " MAGCAL_STATION_RUN_COLUMNS
    " FROM station_runs WHERE station_id = $1 AND kind = $2 AND ($3 = '' OR serial = $3) "
    "AND quality_passed AND created_us > $4 ORDER BY created_us DESC LIMIT $5";
constexpr const char* kPgCountProductionSeries =
    MAGCAL_SERIES_COUNT_AFTER(MAGCAL_PRODUCTION_SERIES("$1"), "$2");
constexpr const char* kPgCountStandardSeries =
    MAGCAL_SERIES_COUNT_AFTER(MAGCAL_STANDARD_SERIES("$1", "$3"), "$2");
constexpr const char* kPgCountRuns =
    "SELECT count(*) FROM station_runs WHERE station_id = $1 AND kind = $2 AND ($3 = '' OR "
    "serial = $3) AND quality_passed AND created_us > $4";
constexpr const char* kPgStationIds =
    "SELECT station_id FROM station_runs WHERE station_id <> '' "
    "UNION SELECT station_id FROM check_standards "
    "UNION SELECT station_id FROM api_keys WHERE station_id IS NOT NULL "
    "ORDER BY 1 LIMIT $1";
constexpr const char* kPgStationRunCount =
    "SELECT count(*), max(created_us) FROM station_runs WHERE station_id = $1";
constexpr const char* kPgStationNamed =
    "SELECT 1 FROM check_standards WHERE station_id = $1 "
    "UNION ALL SELECT 1 FROM api_keys WHERE station_id = $1 LIMIT 1";

std::optional<store::StationSummary> PgSummary(Connection& c, std::string_view id) {
  store::StationSummary s;
  s.id = std::string(id);
  const Result r = c.Exec(kPgStationRunCount, Params().Text(id), "counting a station's runs");
  s.runs = r.Int(0, 0);
  if (const auto last = r.OptionalInt(0, 1)) s.last_run = store::FromUnixMicros(*last);
  if (s.runs == 0 &&
      c.Exec(kPgStationNamed, Params().Text(id), "looking a station up").Rows() == 0) {
    return std::nullopt;
  }
  return s;
}

}  // namespace

store::CheckStandard PostgresStore::AddCheckStandard(const store::CheckStandard& standard) {
  rows::CheckStationQuery(standard.station_id, 1, 1);
  ValidateSerial(standard.serial);
  store::CheckStandard out = standard;
  out.created_at = store::Now();
  const bool added = Write<bool>([&](Connection& w) {
    const Result r = w.Exec(kPgInsertCheckStandard,
                            Params()
                                .Text(out.station_id)
                                .Text(out.serial)
                                .Int(out.interval_s)
                                .Text(out.registered_by)
                                .Int(store::ToUnixMicros(out.created_at)),
                            "storing a check standard");
    return r.Rows() > 0;
  });
  if (!added) {
    throw rows::CheckStandardConflict(out);
  }
  return out;
}

std::vector<store::CheckStandard> PostgresStore::ListCheckStandards(std::string_view station_id) {
  return Read<std::vector<store::CheckStandard>>([&](Connection& c) {
    const Result r =
        c.Exec(kPgListCheckStandards, Params().Text(station_id), "reading check standards");
    std::vector<store::CheckStandard> out;
    for (int i = 0; i < r.Rows(); ++i) out.push_back(rows::ReadCheckStandard(pg::RowView{r, i}));
    return out;
  });
}

store::StationEvent PostgresStore::AddStationEvent(const store::NewStationEvent& event) {
  rows::CheckStationQuery(event.station_id, 1, 1);
  store::StationEvent out = rows::EventOf(event);
  Write<bool>([&](Connection& w) {
    std::int64_t now = store::ToUnixMicros(store::Now());
    const Result last = w.Exec(kPgLastEventTime, {}, "reading the last event time");
    if (const auto t = last.OptionalInt(0, 0)) now = std::max(now, *t + 1);
    const Result r = w.Exec(kPgInsertEvent,
                            Params()
                                .Text(out.station_id)
                                .Text(store::WireName(out.kind))
                                .Text(out.text)
                                .Text(out.who)
                                .Int(store::ToUnixMicros(out.at))
                                .Int(now),
                            "storing a station event");
    out.seq = r.Int(0, 0);
    out.created_at = store::FromUnixMicros(now);
    return true;
  });
  return out;
}

std::vector<store::StationEvent> PostgresStore::ListStationEvents(
    std::string_view station_id, std::optional<store::StationEventKind> kind, int limit) {
  rows::CheckStationQuery(station_id, limit, rows::kMaxStationEvents);
  return Read<std::vector<store::StationEvent>>([&](Connection& c) {
    const Result r =
        c.Exec(kPgListEvents,
               Params().Text(station_id).Text(kind ? store::WireName(*kind) : "").Int(limit),
               "reading station events");
    std::vector<store::StationEvent> out;
    for (int i = 0; i < r.Rows(); ++i) out.push_back(rows::ReadStationEvent(pg::RowView{r, i}));
    return out;
  });
}

std::vector<store::StationRun> PostgresStore::ListStationRuns(const store::StationRunQuery& q) {
  rows::CheckStationQuery(q.station_id, q.limit, rows::kMaxStationRuns);
  return Read<std::vector<store::StationRun>>([&](Connection& c) {
    const Result r = c.Exec(q.newest_first ? kPgRunsNewest : kPgRunsOldest,
                            Params()
                                .Text(q.station_id)
                                .Text(store::WireName(q.kind))
                                .Text(q.serial)
                                .Int(q.after ? store::ToUnixMicros(*q.after) : -1)
                                .Int(q.limit),
                            "reading a station's runs");
    std::vector<store::StationRun> out;
    out.reserve(static_cast<std::size_t>(r.Rows()));
    for (int i = 0; i < r.Rows(); ++i) {
      const pg::RowView row{r, i};
      out.push_back(rows::ReadStationRun(row, row.Bool(4), q.quantities));
    }
    return out;
  });
}

std::int64_t PostgresStore::CountStationRuns(const store::StationRunQuery& q) {
  rows::CheckStationQuery(q.station_id, 1, 1);
  const std::int64_t after = q.after ? store::ToUnixMicros(*q.after) : -1;
  const rows::SeriesShape shape = rows::ShapeOf(q.kind, q.serial);
  return Read<std::int64_t>([&](Connection& c) {
    switch (shape) {
      case rows::SeriesShape::kProduction:
        return c
            .Exec(kPgCountProductionSeries, Params().Text(q.station_id).Int(after),
                  "counting a station's runs")
            .Int(0, 0);
      case rows::SeriesShape::kCheckStandard:
        return c
            .Exec(kPgCountStandardSeries, Params().Text(q.station_id).Int(after).Text(q.serial),
                  "counting a station's runs")
            .Int(0, 0);
      case rows::SeriesShape::kCounted:
        break;
    }
    return c
        .Exec(kPgCountRuns,
              Params().Text(q.station_id).Text(store::WireName(q.kind)).Text(q.serial).Int(after),
              "counting a station's runs")
        .Int(0, 0);
  });
}

std::optional<store::StationSummary> PostgresStore::FindStation(std::string_view station_id) {
  if (station_id.empty()) return std::nullopt;
  return Read<std::optional<store::StationSummary>>(
      [&](Connection& c) { return PgSummary(c, station_id); });
}

std::vector<store::StationSummary> PostgresStore::ListStations() {
  return Read<std::vector<store::StationSummary>>([&](Connection& c) {
    const Result ids = c.Exec(kPgStationIds, Params().Int(rows::kMaxStations), "listing stations");
    std::vector<store::StationSummary> out;
    for (int i = 0; i < ids.Rows(); ++i) {
      if (auto s = PgSummary(c, ids.Text(i, 0))) out.push_back(std::move(*s));
    }
    return out;
  });
}

}  // namespace magcal::storage
