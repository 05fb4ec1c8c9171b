// Storage benchmarks (docs/benchmarks.md, section "Storage (SQLite)"):
//  - storing one calibration with ~390 000 raw samples (a ~25 MB CSV body, the size of a
//    station's full paper protocol), durable (WAL, synchronous=FULL) on a file;
//  - reading the current parameter set of a sensor (target >= 50 000 reads/s, one thread).

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "magcal/common/digest.h"
#include "magcal/storage/sqlite_store.h"

namespace {

using magcal::storage::SqliteStore;
namespace store = magcal::store;

class TempDb {
 public:
  TempDb() {
    dir_ = std::filesystem::temp_directory_path() /
           ("magcal-storage-bench-" + std::to_string(::getpid()) + "-" + magcal::RandomHex(4));
    std::filesystem::create_directories(dir_);
  }
  ~TempDb() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TempDb(const TempDb&) = delete;
  TempDb& operator=(const TempDb&) = delete;
  [[nodiscard]] std::string path() const { return (dir_ / "bench.db").string(); }

 private:
  std::filesystem::path dir_;
};

// A CSV body like a station sends: segment, three encoder angles and three output voltages
// with the digits a 24-bit ADC and a 0.001 deg encoder give, noise in the last digits.
std::string ProtocolCsv(int rows) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 2e-5);
  std::string csv = "segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz\n";
  csv.reserve(static_cast<std::size_t>(rows) * 66);
  char line[160];
  for (int i = 0; i < rows; ++i) {
    const int segment = i / 3250;
    const double angle = (i % 3250) * (360.0 / 3250.0);
    const double a = angle * 0.017453292519943295;
    std::snprintf(line, sizeof line, "%d,%.4f,%.4f,%.4f,%.9f,%.9f,%.9f\n", segment,
                  segment % 3 == 0 ? angle : 0.0, segment % 3 == 1 ? angle : 0.0,
                  segment % 3 == 2 ? angle : 0.0, 2.5 + 0.12 * std::cos(a) + noise(rng),
                  2.5 + 0.12 * std::sin(a) + noise(rng),
                  2.5 + 0.09 * std::cos(0.5 * a) + noise(rng));
    csv += line;
  }
  return csv;
}

store::NewCalibration Calibration(const std::string& serial, std::string body) {
  store::NewCalibration c;
  c.serial = serial;
  c.status = store::CalibrationStatus::kAccepted;
  c.station_id = "line2-table1";
  c.method = "paper";
  c.site = {30.67, 104.06, 500.0, "2020-01-01"};
  c.reference = {"igrf14", 33968.3, -1348.9, 37938.9, 50941.4, 48.138, -2.274};
  c.parameters.unit.assign(1, 'V');  // not = "V": GCC 12 -O3 false -Wrestrict (bug 105329)
  c.parameters.model.matrix << 4.9e-5, 1e-7, -2e-7, 3e-7, 5.1e-5, 1e-7, -1e-7, 2e-7, 5.0e-5;
  c.parameters.model.offset << 2.5, 2.49, 2.51;
  c.quality_passed = true;
  c.samples = {"text/csv", "", std::move(body)};
  return c;
}

store::RenderedCalibration Render(const store::NewCalibration& c, const store::Assigned& a) {
  // About the size of the API's calibration resource.
  std::string doc = "{\"id\":\"" + a.id + "\",\"serial\":\"" + c.serial +
                    "\",\"version\":" + std::to_string(a.version.value_or(0)) + ",\"quality\":{";
  doc.append(1500, ' ');
  doc += "}}";
  return {doc, "sha256:" + magcal::Sha256Hex(doc)};
}

void BM_StoreCalibrationWith390kSamples(benchmark::State& state) {
  const std::string csv = ProtocolCsv(390000);
  TempDb db;
  auto s = SqliteStore::Open({db.path(), 2, 10000});
  int n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto c = Calibration("BENCH-" + std::to_string(n++ % 4), csv);  // the copy is not timed
    state.ResumeTiming();
    benchmark::DoNotOptimize(s->AddCalibration(c, Render, std::nullopt));
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(csv.size()));
  state.counters["csv_MB"] = static_cast<double>(csv.size()) / 1e6;
  state.counters["rows"] = 390000;
}
BENCHMARK(BM_StoreCalibrationWith390kSamples)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_ReadCurrentParameters(benchmark::State& state) {
  TempDb db;
  auto s = SqliteStore::Open({db.path(), 2, 10000});
  constexpr int kSensors = 200;
  for (int i = 0; i < kSensors; ++i) {
    for (int v = 0; v < 3; ++v) {
      s->AddCalibration(Calibration("SN-" + std::to_string(i), "segment,vx\n0,2.5\n"), Render,
                        std::nullopt);
    }
  }
  std::vector<std::string> serials;
  for (int i = 0; i < kSensors; ++i) serials.push_back("SN-" + std::to_string(i));
  std::size_t i = 0;
  for (auto _ : state) {
    auto p = s->FindCurrentParameters(serials[i++ % serials.size()]);
    if (!p || p->version != 3) state.SkipWithError("wrong current parameter set");
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReadCurrentParameters);

}  // namespace

BENCHMARK_MAIN();
