// Writes the paper protocol (docs/spec/model.md §10: 220 segments, 360 samples per turn,
// 5 turns = 396 000 samples per repetition) as a submission body, JSON or CSV, for the
// HTTP benchmarks (tests/benchmarks/http_bench.sh: one repetition, method robust;
// tests/benchmarks/compare.sh: both repetitions, the second as "validate", method auto).
// The body itself is paper_protocol_body.h's.
//   magcal-http-make-body json|csv OUT [REPETITIONS [METHOD [SAMPLES_PER_TURN [TURNS]]]]
// (defaults: 1 repetition, method robust, the protocol's 360 samples per turn and 5 turns;
// tests/benchmarks/growth.sh varies the last two for the cost-growth table).

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "magcal/wire/calibration_request.h"
#include "paper_protocol_body.h"

int main(int argc, char** argv) {
  const std::string repetitions = argc > 3 ? argv[3] : "1";
  const int samples_per_turn = argc > 5 ? std::atoi(argv[5]) : 360;
  const int turns = argc > 6 ? std::atoi(argv[6]) : 5;
  if (argc < 3 || argc > 7 || (repetitions != "1" && repetitions != "2") || samples_per_turn < 8 ||
      turns < 1) {
    std::cerr << "usage: magcal-http-make-body json|csv OUT [1|2] [METHOD] [SAMPLES_PER_TURN>=8] "
                 "[TURNS>=1]\n";
    return 2;
  }
  const std::string format = argv[1];
  const magcal::wire::CalibrationRequest r = magcal::bench::PaperProtocolRequest(
      repetitions == "2", argc > 4 ? argv[4] : "robust", samples_per_turn, turns);
  std::ofstream out(argv[2], std::ios::binary);
  out << (format == "csv" ? magcal::wire::RenderSamplesCsv(r.table)
                          : magcal::wire::RenderCalibrationJson(r));
  std::cerr << r.table.rows.size() << " samples\n";
  return out ? 0 : 1;
}
