// Site-field evaluation throughput (points per second) of magcal::FieldModel,
// one benchmark per model, on a fixed pseudo-random set of valid points.
// Results: docs/benchmarks.md, section "Site field (core/geomag)".

#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "magcal/geomag/field_model.h"

namespace {

const magcal::FieldModel& Model() {
  static const magcal::FieldModel model = magcal::FieldModel::LoadDefault();
  return model;
}

struct Point {
  double lat, lon, alt, year;
};

// A fixed linear congruential sequence: every run evaluates the same points.
std::vector<Point> Points(magcal::GeomagModelId id) {
  const magcal::GeomagValidity v = Model().Validity(id);
  std::vector<Point> points;
  std::uint64_t s = 12345;
  auto next = [&s] {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) / 9007199254740992.0;  // [0, 1)
  };
  for (int i = 0; i < 4096; ++i) {
    points.push_back({-90.0 + 180.0 * next(), -180.0 + 360.0 * next(), 5000.0 * next(),
                      v.min_year + (v.max_year - v.min_year) * next()});
  }
  return points;
}

void BM_FieldEvaluate(benchmark::State& state, magcal::GeomagModelId id) {
  const std::vector<Point> points = Points(id);
  const magcal::FieldModel& model = Model();
  std::size_t i = static_cast<std::size_t>(state.thread_index()) * 977;
  for (auto _ : state) {
    const Point& p = points[i++ % points.size()];
    benchmark::DoNotOptimize(model.Evaluate(id, p.lat, p.lon, p.alt, p.year));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_ChengduIgrf14(benchmark::State& state) {
  const magcal::FieldModel& model = Model();
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        model.Evaluate(magcal::GeomagModelId::kIgrf14, 30.67, 104.06, 500.0, 2020.0));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

BENCHMARK_CAPTURE(BM_FieldEvaluate, igrf14, magcal::GeomagModelId::kIgrf14)->ThreadRange(1, 2);
BENCHMARK_CAPTURE(BM_FieldEvaluate, igrf13, magcal::GeomagModelId::kIgrf13);
BENCHMARK_CAPTURE(BM_FieldEvaluate, wmm2025, magcal::GeomagModelId::kWmm2025)->ThreadRange(1, 2);
BENCHMARK(BM_ChengduIgrf14);

}  // namespace

BENCHMARK_MAIN();
