// Writes the paper protocol (docs/spec/model.md §10: 220 segments, 360 samples per turn,
// 5 turns = 396 000 samples per repetition) as a submission body, JSON or CSV, for the
// HTTP benchmarks (tests/benchmarks/http_bench.sh: one repetition, method robust;
// tests/benchmarks/compare.sh: both repetitions, the second as "validate", method auto).
// The outputs are rounded to 1 µV, as a station's ADC reads them (a 0–5 V, 22-bit
// converter resolves 1.2 µV; the simulated noise is 1000 times that), so that the numbers
// are as long as a station's are, not 17 digits of simulated noise.
//   magcal-http-make-body json|csv OUT [REPETITIONS [METHOD [SAMPLES_PER_TURN [TURNS]]]]
// (defaults: 1 repetition, method robust, the protocol's 360 samples per turn and 5 turns;
// tests/benchmarks/growth.sh varies the last two for the cost-growth table).

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "magcal/sim/simulator.h"
#include "magcal/wire/calibration_request.h"

int main(int argc, char** argv) {
  const std::string repetitions = argc > 3 ? argv[3] : "1";
  const int samples_per_turn = argc > 5 ? std::atoi(argv[5]) : 360;
  const int turns = argc > 6 ? std::atoi(argv[6]) : 5;
  if (argc < 3 || argc > 7 || (repetitions != "1" && repetitions != "2") ||
      samples_per_turn < 8 || turns < 1) {
    std::cerr << "usage: magcal-http-make-body json|csv OUT [1|2] [METHOD] [SAMPLES_PER_TURN>=8] "
                 "[TURNS>=1]\n";
    return 2;
  }
  const std::string format = argv[1];
  magcal::sim::SimulationOptions o = magcal::sim::SimulationOptions::ScenarioA();
  o.evaluation_repetition = repetitions == "2";
  o.samples_per_turn = samples_per_turn;
  o.turns = turns;
  magcal::sim::Simulation s = magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, o);
  for (magcal::Sample& row : s.table.rows) row.v = (row.v * 1e6).array().round() / 1e6;
  magcal::wire::CalibrationRequest r;
  r.station_id = "bench";
  r.site = {30.67, 104.06, 500.0, "2020-01-01"};
  r.reference.model = "igrf13";
  r.method = argc > 4 ? argv[4] : "robust";
  r.table = s.table;
  std::ofstream out(argv[2], std::ios::binary);
  out << (format == "csv" ? magcal::wire::RenderSamplesCsv(r.table)
                          : magcal::wire::RenderCalibrationJson(r));
  std::cerr << s.table.rows.size() << " samples\n";
  return out ? 0 : 1;
}
