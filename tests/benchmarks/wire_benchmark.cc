// Ingest speed of a full repetition (~390 000 synthetic rows) and of the paper protocol's
// two repetitions (778 176 rows, 44 MB of JSON, 56 MB of CSV, paper_protocol_body.h: the
// body of magcal-http-make-body json|csv OUT 2 auto) through the wire parsers.
//   build/<dir>/tests/benchmarks/wire_benchmark [--benchmark_filter=TwoRepetitions]
// Counters: bytes_per_second (body bytes), rows/s, and peak_rss_MiB (the
// process's peak resident set after the run, getrusage) with body_MiB, so
// peak/body can be compared with the 8x target.

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <string>

#include "magcal/wire/calibration_request.h"
#include "magcal/wire/gzip.h"
#include "paper_protocol_body.h"

namespace {

constexpr int kRows = 390000;

magcal::wire::CalibrationRequest MakeRequest() {
  magcal::wire::CalibrationRequest r;
  r.site = {30.67, 104.06, 500.0, "2020-01-01"};
  for (int s = 0; s < 39; ++s) {
    r.table.segments.push_back(
        {s, s % 2 == 0 ? magcal::SegmentKind::kRollSweep : magcal::SegmentKind::kYawSweep,
         magcal::SegmentRole::kFit});
  }
  r.table.rows.reserve(kRows);
  for (int i = 0; i < kRows; ++i) {
    magcal::Sample s;
    s.segment = i / 10000;
    s.yaw_deg = (i / 1000 % 12) * 30.0;
    s.pitch_deg = (i / 500 % 7) * 15.0 - 45.0;
    s.roll_deg = (i % 1000) * 0.36;
    // Six significant digits, as an ADC-backed station would send.
    s.v = Eigen::Vector3d(2.5 + (i % 977) * 1.0e-4, 2.2 + (i % 613) * 1.3e-4,
                          2.7 - (i % 389) * 0.9e-4);
    r.table.rows.push_back(s);
  }
  return r;
}

const std::string& JsonBody() {
  static const std::string body = magcal::wire::RenderCalibrationJson(MakeRequest());
  return body;
}
const std::string& CsvBody() {
  static const std::string body = magcal::wire::RenderSamplesCsv(MakeRequest().table);
  return body;
}
const std::string& PaperJsonBody() {
  static const std::string body = magcal::bench::PaperProtocolBody(false, true, "auto");
  return body;
}
const std::string& PaperCsvBody() {
  static const std::string body = magcal::bench::PaperProtocolBody(true, true, "auto");
  return body;
}
const magcal::wire::QueryParams& CsvQuery() {
  static const magcal::wire::QueryParams query = {
      {"latitude_deg", "30.67"}, {"longitude_deg", "104.06"}, {"date", "2020-01-01"}};
  return query;
}

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

void Report(benchmark::State& state, const std::string& body, std::size_t rows = kRows) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(body.size()));
  state.counters["rows_per_s"] =
      benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["body_MiB"] = static_cast<double>(body.size()) / (1024.0 * 1024.0);
  state.counters["peak_rss_MiB"] = PeakRssMiB();
}

void BM_ParseJson390k(benchmark::State& state) {
  const std::string& body = JsonBody();
  for (auto _ : state) {
    auto request = magcal::wire::ParseCalibrationJson(body);
    benchmark::DoNotOptimize(request.table.rows.data());
  }
  Report(state, body);
}
BENCHMARK(BM_ParseJson390k)->Unit(benchmark::kMillisecond);

void BM_ParseCsv390k(benchmark::State& state) {
  const std::string& body = CsvBody();
  for (auto _ : state) {
    auto request = magcal::wire::ParseCalibrationCsv(body, CsvQuery());
    benchmark::DoNotOptimize(request.table.rows.data());
  }
  Report(state, body);
}
BENCHMARK(BM_ParseCsv390k)->Unit(benchmark::kMillisecond);

void BM_ParseJsonTwoRepetitions(benchmark::State& state) {
  const std::string& body = PaperJsonBody();
  std::size_t rows = 0;
  for (auto _ : state) {
    auto request = magcal::wire::ParseCalibrationJson(body);
    rows = request.table.rows.size();
    benchmark::DoNotOptimize(request.table.rows.data());
  }
  Report(state, body, rows);
}
BENCHMARK(BM_ParseJsonTwoRepetitions)->Unit(benchmark::kMillisecond);

void BM_ParseCsvTwoRepetitions(benchmark::State& state) {
  const std::string& body = PaperCsvBody();
  std::size_t rows = 0;
  for (auto _ : state) {
    auto request = magcal::wire::ParseCalibrationCsv(body, CsvQuery());
    rows = request.table.rows.size();
    benchmark::DoNotOptimize(request.table.rows.data());
  }
  Report(state, body, rows);
}
BENCHMARK(BM_ParseCsvTwoRepetitions)->Unit(benchmark::kMillisecond);

void BM_GunzipJson390k(benchmark::State& state) {
  const std::string packed = magcal::wire::GzipCompress(JsonBody());
  for (auto _ : state) {
    auto plain = magcal::wire::GzipDecompress(packed, std::size_t{256} << 20);
    benchmark::DoNotOptimize(plain.data());
  }
  Report(state, JsonBody());
  state.counters["gzip_MiB"] = static_cast<double>(packed.size()) / (1024.0 * 1024.0);
}
BENCHMARK(BM_GunzipJson390k)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
