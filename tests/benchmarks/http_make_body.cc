// Writes one full repetition of the paper protocol (docs/spec/model.md §10: 220 segments,
// 360 samples per turn, 5 turns = 396 000 samples) as a submission body, JSON or
// CSV, for the HTTP ingest benchmark (tests/benchmarks/http_bench.sh).
//   magcal-http-make-body json|csv OUT

#include <fstream>
#include <iostream>
#include <string>

#include "magcal/sim/simulator.h"
#include "magcal/wire/calibration_request.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: magcal-http-make-body json|csv OUT\n";
    return 2;
  }
  const std::string format = argv[1];
  magcal::sim::SimulationOptions o = magcal::sim::SimulationOptions::ScenarioA();
  o.evaluation_repetition = false;
  const magcal::sim::Simulation s = magcal::sim::SimulateProtocol(magcal::sim::ErrorProfile{}, o);
  magcal::wire::CalibrationRequest r;
  r.station_id = "bench";
  r.site = {30.67, 104.06, 500.0, "2020-01-01"};
  r.reference.model = "igrf13";
  r.method = "robust";
  r.table = s.table;
  std::ofstream out(argv[2], std::ios::binary);
  out << (format == "csv" ? magcal::wire::RenderSamplesCsv(r.table)
                          : magcal::wire::RenderCalibrationJson(r));
  std::cerr << s.table.rows.size() << " samples\n";
  return out ? 0 : 1;
}
