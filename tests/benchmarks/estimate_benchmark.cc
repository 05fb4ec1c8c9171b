// Estimators on one full repetition of the docs/spec/model.md §10 protocol
// (389 088 samples: 216 sweeps × 5 turns × 360 samples + 288 statics).
// Targets (issue 4): linear ≤ 20 ms, robust ≤ 300 ms.
#include <benchmark/benchmark.h>

#include "magcal/estimate/fit_data.h"
#include "magcal/estimate/linear.h"
#include "magcal/estimate/robust.h"
#include "magcal/estimate/sweep_summary.h"
#include "magcal/sim/simulator.h"

namespace {

using magcal::SegmentRole;

const magcal::sim::Simulation& Repetition() {
  static const magcal::sim::Simulation s = [] {
    auto o = magcal::sim::SimulationOptions::ScenarioB();
    o.evaluation_repetition = false;  // one repetition: the calibration data only
    o.seed = 7;
    return magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, o);
  }();
  return s;
}

void BM_Linear(benchmark::State& state) {
  const auto& s = Repetition();
  const auto rows = magcal::RowsWithRole(s.table, SegmentRole::kFit);
  for (auto _ : state) {
    benchmark::DoNotOptimize(magcal::FitLinear(s.table, rows, s.reference_field.nse_nT));
  }
  state.counters["samples"] = static_cast<double>(rows.size());
}
BENCHMARK(BM_Linear)->Unit(benchmark::kMillisecond);

void BM_SweepSummaries(benchmark::State& state) {
  const auto& s = Repetition();
  const auto rows = magcal::RowsWithRole(s.table, SegmentRole::kFit);
  for (auto _ : state) benchmark::DoNotOptimize(magcal::SummariseSweeps(s.table, rows));
}
BENCHMARK(BM_SweepSummaries)->Unit(benchmark::kMillisecond);

/// Linear start + robust refinement with covariance, the `robust` method's estimator.
void BM_LinearPlusRobust(benchmark::State& state) {
  const auto& s = Repetition();
  const auto rows = magcal::RowsWithRole(s.table, SegmentRole::kFit);
  for (auto _ : state) {
    const auto lin = magcal::FitLinear(s.table, rows, s.reference_field.nse_nT);
    benchmark::DoNotOptimize(magcal::FitRobust(s.table, rows, s.reference_field, lin.model));
  }
}
BENCHMARK(BM_LinearPlusRobust)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
