// Writes the paper protocol (docs/spec/model.md §10: 220 segments, 360 samples per turn,
// 5 turns = 396 000 samples per repetition) as a submission body, JSON or CSV, for the
// HTTP benchmarks (tests/benchmarks/http_bench.sh: one repetition, method robust;
// tests/benchmarks/compare.sh: both repetitions, the second as "validate", method auto).
// The body itself is paper_protocol_body.h's.
//   magcal-http-make-body json|csv OUT [REPETITIONS (1|2, default 1)] [METHOD (default robust)]

#include <fstream>
#include <iostream>
#include <string>

#include "magcal/wire/calibration_request.h"
#include "paper_protocol_body.h"

int main(int argc, char** argv) {
  const std::string repetitions = argc > 3 ? argv[3] : "1";
  if (argc < 3 || argc > 5 || (repetitions != "1" && repetitions != "2")) {
    std::cerr << "usage: magcal-http-make-body json|csv OUT [1|2] [METHOD]\n";
    return 2;
  }
  const std::string format = argv[1];
  const magcal::wire::CalibrationRequest r =
      magcal::bench::PaperProtocolRequest(repetitions == "2", argc > 4 ? argv[4] : "robust");
  std::ofstream out(argv[2], std::ios::binary);
  out << (format == "csv" ? magcal::wire::RenderSamplesCsv(r.table)
                          : magcal::wire::RenderCalibrationJson(r));
  std::cerr << r.table.rows.size() << " samples\n";
  return out ? 0 : 1;
}
