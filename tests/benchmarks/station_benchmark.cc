// What a station's bookkeeping costs (docs/benchmarks.md "Stations"): reading and charting a
// history of 10 000 runs (GET /v1/stations/{id} and every POST of that station load it), the
// POST's second assessment with its own run appended, and GET /v1/stations/{id} end to end
// over loopback HTTP against the service in this process (load, charts, JSON, the socket).
//
//   station_benchmark --benchmark_min_time=1
//   MAGCAL_BENCH_POSTGRES=postgresql://USER@HOST:PORT/DB station_benchmark
//
// With MAGCAL_BENCH_POSTGRES the station histories are seeded into that database (an empty
// one: tests/benchmarks/postgres_bench.sh makes it) instead of an in-memory SQLite file.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <thread>

#include "magcal/api/http_server.h"
#include "magcal/geomag/field_model.h"
#include "magcal/storage/postgres_store.h"
#include "magcal/storage/sqlite_store.h"
#include "magcal/testing/station_runs.h"
#include "station_book.h"
// After Eigen (through the headers above): <resolv.h>, which httplib.h includes, defines _res.
#include <httplib.h>

namespace {

using namespace magcal;

constexpr int kCheckStandardEvery = 10;  // one check-standard run per 9 production runs

const char* const kQuantities[] = {"gain_x",
                                   "gain_y",
                                   "gain_z",
                                   "non_orthogonality_xy_deg",
                                   "non_orthogonality_xz_deg",
                                   "non_orthogonality_yz_deg",
                                   "misalignment_x_deg",
                                   "misalignment_y_deg",
                                   "misalignment_z_deg",
                                   "offset_x",
                                   "offset_y",
                                   "offset_z",
                                   "residual_ratio",
                                   "angle_sigma_deg",
                                   "inclination_offset_deg",
                                   "declination_offset_deg",
                                   "total_field_offset_nT"};

// One station per history size, so that every size can live in one PostgreSQL database.
std::string StationOf(int runs) { return "line2-table1-" + std::to_string(runs); }

store::NewCalibration Run(const std::string& station, int i, std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const bool cs = i % kCheckStandardEvery == 0;
  std::vector<store::MonitoredValue> values;
  for (const char* q : kQuantities) values.push_back({q, 1.0 + 0.01 * n01(rng)});
  return testing::StationCalibration(
      cs ? "CS-1" : "P-" + std::to_string(i), station,
      cs ? store::StationRunKind::kCheckStandard : store::StationRunKind::kProduction,
      std::move(values));
}

// The store a history of `runs` runs is seeded into: in-memory SQLite, or the PostgreSQL
// database MAGCAL_BENCH_POSTGRES names (one database for every size: see StationOf).
std::unique_ptr<store::Store> OpenStore() {
  if (const char* conninfo = std::getenv("MAGCAL_BENCH_POSTGRES")) {
    storage::PostgresStoreOptions o;
    o.conninfo = conninfo;
    return storage::PostgresStore::Open(o);
  }
  return storage::SqliteStore::Open({":memory:", 2, 10000});
}

// A station with `runs` runs in its history (one store per size, made once).
store::Store& Seeded(int runs) {
  static std::map<int, std::unique_ptr<store::Store>> stores;
  auto& s = stores[runs];
  if (!s) {
    s = OpenStore();
    std::mt19937_64 rng(2);
    const std::string station = StationOf(runs);
    // A PostgreSQL database seeded by an earlier run (postgres_bench.sh seeds, vacuums as
    // autovacuum would, then measures) is used as it is.
    if (const auto seeded = s->FindStation(station); seeded && seeded->runs >= runs) return *s;
    s->AddCalibration(Run(station, 0, rng), nullptr, std::nullopt);  // the sensor CS-1 exists
    s->AddCheckStandard({station, "CS-1", 7 * 86400, "admin", {}});
    for (int i = 1; i < runs; ++i) s->AddCalibration(Run(station, i, rng), nullptr, std::nullopt);
  }
  return *s;
}

void BM_LoadStation(benchmark::State& state) {
  store::Store& s = Seeded(static_cast<int>(state.range(0)));
  const api::detail::StationSettings settings{12, 10};
  for (auto _ : state) {
    auto book = api::detail::LoadStation(s, StationOf(static_cast<int>(state.range(0))), settings,
                                         store::ToUnixMicros(store::Now()));
    benchmark::DoNotOptimize(book.assessment.state);
  }
}
// The whole history (what GET /v1/stations/{id}?points=all loads).
BENCHMARK(BM_LoadStation)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// What a POST reads and charts: the baseline and the newest runs (LoadStation's window).
void BM_LoadStationPostWindow(benchmark::State& state) {
  store::Store& s = Seeded(static_cast<int>(state.range(0)));
  const api::detail::StationSettings settings{12, 10};
  for (auto _ : state) {
    auto book = api::detail::LoadStation(s, StationOf(static_cast<int>(state.range(0))), settings,
                                         store::ToUnixMicros(store::Now()), api::detail::kWindow);
    benchmark::DoNotOptimize(book.assessment.state);
  }
}
BENCHMARK(BM_LoadStationPostWindow)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// Counting the production series since the baseline's start (what aligns the window to whole
// groups): the newest run's ordinal minus the last one's before the start, flat in N
// (storage/migrations/0005_station_run_ordinals.sql).
void BM_CountProductionSeries(benchmark::State& state) {
  store::Store& s = Seeded(static_cast<int>(state.range(0)));
  store::StationRunQuery q;
  q.station_id = StationOf(static_cast<int>(state.range(0)));
  q.kind = store::StationRunKind::kProduction;
  q.after = store::FromUnixMicros(0);
  for (auto _ : state) benchmark::DoNotOptimize(s.CountStationRuns(q));
  state.counters["runs"] = static_cast<double>(s.CountStationRuns(q));
}
BENCHMARK(BM_CountProductionSeries)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// A POST's whole station bookkeeping: the window load before the calibration is stored
// (JudgeStation) and the second assessment with its own run after (RecordStation).
void BM_PostBookkeeping(benchmark::State& state) {
  store::Store& s = Seeded(static_cast<int>(state.range(0)));
  const api::detail::StationSettings settings{12, 10};
  std::mt19937_64 rng(4);
  store::StationRun run{"x",          "CS-1",
                        store::Now(), store::StationRunKind::kCheckStandard,
                        true,         Run("x", 0, rng).monitored};
  for (auto _ : state) {
    auto book = api::detail::LoadStation(s, StationOf(static_cast<int>(state.range(0))), settings,
                                         store::ToUnixMicros(store::Now()), api::detail::kWindow);
    api::detail::AssessWithRun(book, settings, run, store::ToUnixMicros(store::Now()));
    benchmark::DoNotOptimize(book.assessment.state);
  }
}
BENCHMARK(BM_PostBookkeeping)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_AssessWithOneMoreRun(benchmark::State& state) {
  store::Store& s = Seeded(static_cast<int>(state.range(0)));
  const api::detail::StationSettings settings{12, 10};
  auto book = api::detail::LoadStation(s, StationOf(static_cast<int>(state.range(0))), settings,
                                       store::ToUnixMicros(store::Now()));
  std::mt19937_64 rng(3);
  store::StationRun run{"x",          "CS-1",
                        store::Now(), store::StationRunKind::kCheckStandard,
                        true,         Run("x", 0, rng).monitored};
  for (auto _ : state) {
    api::detail::AssessWithRun(book, settings, run, store::ToUnixMicros(store::Now()));
    benchmark::DoNotOptimize(book.assessment.state);
  }
}
BENCHMARK(BM_AssessWithOneMoreRun)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);

// The service on a free loopback port over the seeded store of `runs` (open mode), one per size.
struct Service {
  FieldModel field = FieldModel::LoadDefault();
  std::unique_ptr<api::HttpServer> server;
  std::thread thread;
  int port = 0;
  explicit Service(store::Store& s) {
    api::ServerOptions o;
    o.port = 0;
    o.threads = 4;
    o.open_mode = true;
    server = std::make_unique<api::HttpServer>(
        o, api::ServiceDependencies{&field, &s, [](std::string_view) {}, nullptr});
    port = server->Bind();
    thread = std::thread([this] { server->Run(); });
  }
  ~Service() {
    server->Stop();
    thread.join();
  }
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;
};

Service& Serving(int runs) {
  store::Store& seeded = Seeded(runs);  // first: the stores outlive the services at exit
  static std::map<int, std::unique_ptr<Service>> services;
  auto& s = services[runs];
  if (!s) s = std::make_unique<Service>(seeded);
  return *s;
}

// GET /v1/stations/{id} as a client sees it: the default answer (the newest 100 judged points
// per chart) and ?points=all (every point of the history); the body's size is reported.
void GetStation(benchmark::State& state, const char* query) {
  Service& svc = Serving(static_cast<int>(state.range(0)));
  httplib::Client client("127.0.0.1", svc.port);
  client.set_keep_alive(true);
  const std::string path = "/v1/stations/" + StationOf(static_cast<int>(state.range(0))) + query;
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto res = client.Get(path.c_str());
    if (!res || res->status != 200) {
      state.SkipWithError("GET /v1/stations/{id} failed");
      return;
    }
    bytes = res->body.size();
    benchmark::DoNotOptimize(res->body.data());
  }
  state.counters["body_bytes"] = static_cast<double>(bytes);
}
void BM_GetStationHttp(benchmark::State& state) { GetStation(state, ""); }
void BM_GetStationHttpAllPoints(benchmark::State& state) { GetStation(state, "?points=all"); }
BENCHMARK(BM_GetStationHttp)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GetStationHttpAllPoints)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
