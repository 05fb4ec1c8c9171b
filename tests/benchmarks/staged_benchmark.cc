// The paper's staged solve (docs/spec/model.md §6) of one full repetition of the §10
// protocol: 216 sweeps × 5 turns × 360 samples + 288 static points = 389 088
// samples. Target ≤ 50 ms on the 2-core development machine.
#include <benchmark/benchmark.h>

#include "magcal/calib/staged.h"
#include "magcal/sim/simulator.h"

namespace {

const magcal::sim::Simulation& Repetition() {
  static const magcal::sim::Simulation s = [] {
    auto o = magcal::sim::SimulationOptions::ScenarioA();
    o.evaluation_repetition = false;
    return magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, o);
  }();
  return s;
}

void BM_StagedSolveOneRepetition(benchmark::State& state) {
  const auto& s = Repetition();
  magcal::calib::StagedOptions options;
  if (state.range(0) == 1) options.extremes.method = magcal::calib::ExtremesMethod::kMaxMin;
  for (auto _ : state) {
    auto r = magcal::calib::SolveStaged(s.table, s.reference_field, options);
    benchmark::DoNotOptimize(r.model.matrix.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(s.table.rows.size()));
  state.SetLabel(state.range(0) == 1 ? "max/min extremes" : "sinusoid extremes");
}
BENCHMARK(BM_StagedSolveOneRepetition)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_GeneralisedSweepsOneRepetition(benchmark::State& state) {
  const auto& s = Repetition();
  for (auto _ : state) {
    auto r = magcal::calib::SolveGeneralisedSweeps(s.table, s.reference_field);
    benchmark::DoNotOptimize(r.model.matrix.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(s.table.rows.size()));
}
BENCHMARK(BM_GeneralisedSweepsOneRepetition)->Unit(benchmark::kMillisecond);

void BM_SimulateOneRepetition(benchmark::State& state) {
  auto o = magcal::sim::SimulationOptions::ScenarioA();
  o.evaluation_repetition = false;
  for (auto _ : state) {
    auto s = magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, o);
    benchmark::DoNotOptimize(s.table.rows.data());
  }
}
BENCHMARK(BM_SimulateOneRepetition)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
