// Peak memory of parsing one full repetition (390 000 rows), in a fresh process:
//   wire_peak_rss make json|csv FILE    writes the body to FILE
//   wire_peak_rss parse json|csv FILE   reads FILE, parses it, prints body size and peak RSS
// (A Google Benchmark process holds both bodies and earlier runs; this one holds one body.)

#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "magcal/wire/calibration_request.h"

namespace {
long PeakKiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: wire_peak_rss make|parse json|csv FILE\n");
    return 2;
  }
  const std::string mode = argv[1];
  const std::string format = argv[2];
  if (mode == "parse") {
    std::ifstream in(argv[3], std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    const std::string body = std::move(text).str();
    const long before = PeakKiB();
    std::size_t rows = 0;
    if (format == "csv") {
      rows = magcal::wire::ParseCalibrationCsv(
                 body,
                 {{"latitude_deg", "30.67"}, {"longitude_deg", "104.06"}, {"date", "2020-01-01"}})
                 .table.rows.size();
    } else {
      rows = magcal::wire::ParseCalibrationJson(body).table.rows.size();
    }
    const long after = PeakKiB();
    std::printf(
        "format=%s rows=%zu body_MiB=%.1f peak_rss_before_parse_MiB=%.1f "
        "peak_rss_MiB=%.1f peak_over_body=%.2f\n",
        format.c_str(), rows, static_cast<double>(body.size()) / 1048576.0,
        static_cast<double>(before) / 1024.0, static_cast<double>(after) / 1024.0,
        static_cast<double>(after) * 1024.0 / static_cast<double>(body.size()));
    return 0;
  }
  magcal::wire::CalibrationRequest r;
  r.site = {30.67, 104.06, 500.0, "2020-01-01"};
  r.table.segments.push_back({0, magcal::SegmentKind::kRollSweep, magcal::SegmentRole::kFit});
  r.table.rows.resize(390000);
  for (std::size_t i = 0; i < r.table.rows.size(); ++i) {
    auto& s = r.table.rows[i];
    s.roll_deg = static_cast<double>(i % 1000) * 0.36;
    s.yaw_deg = static_cast<double>(i / 1000 % 12) * 30.0;
    s.v = Eigen::Vector3d(2.5 + static_cast<double>(i % 977) * 1.0e-4,
                          2.2 + static_cast<double>(i % 613) * 1.3e-4,
                          2.7 - static_cast<double>(i % 389) * 0.9e-4);
  }
  const std::string body = format == "csv" ? magcal::wire::RenderSamplesCsv(r.table)
                                           : magcal::wire::RenderCalibrationJson(r);
  std::ofstream(argv[3], std::ios::binary) << body;
  return 0;
}
