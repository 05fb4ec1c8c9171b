#include "magcal/estimate/thermal_run.h"

#include <algorithm>
#include <cstddef>
#include <string>
#include <unordered_map>

#include "magcal/common/error.h"

namespace magcal {
namespace {

double Median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

}  // namespace

std::vector<SampleTable> SplitIntoPlateaus(const SampleTable& run, double min_separation_C) {
  if (run.temperature_C.size() != run.rows.size() || run.rows.empty()) {
    throw Error(ErrorKind::kUnprocessable,
                "the run carries no temperature_C column: its segments cannot be grouped into "
                "chamber plateaus (record the sensor's temperature on every row)");
  }
  const std::unordered_map<int, std::size_t> index = run.SegmentPositions();
  std::vector<std::vector<double>> temps(run.segments.size());
  for (std::size_t r = 0; r < run.rows.size(); ++r) {
    const auto it = index.find(run.rows[r].segment);
    if (it != index.end()) temps[it->second].push_back(run.temperature_C[r]);
  }
  std::vector<std::pair<double, std::size_t>> order;  // (median, segment index)
  for (std::size_t i = 0; i < run.segments.size(); ++i) {
    if (temps[i].empty()) {
      throw Error(ErrorKind::kUnprocessable,
                  "segment " + std::to_string(run.segments[i].id) + " has no rows");
    }
    order.emplace_back(Median(std::move(temps[i])), i);
  }
  std::sort(order.begin(), order.end());
  std::vector<std::size_t> plateau_of(run.segments.size());
  std::size_t plateaus = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k > 0 && order[k].first - order[k - 1].first >= 0.5 * min_separation_C) ++plateaus;
    plateau_of[order[k].second] = plateaus;
  }
  std::vector<SampleTable> out(plateaus + 1);
  for (SampleTable& t : out) t.attitudes_known = run.attitudes_known;
  for (std::size_t i = 0; i < run.segments.size(); ++i) {
    out[plateau_of[i]].segments.push_back(run.segments[i]);
  }
  for (std::size_t r = 0; r < run.rows.size(); ++r) {
    const auto it = index.find(run.rows[r].segment);
    if (it == index.end()) continue;  // a row of no declared segment: the parser refuses those
    SampleTable& t = out[plateau_of[it->second]];
    t.rows.push_back(run.rows[r]);
    t.temperature_C.push_back(run.temperature_C[r]);
  }
  return out;
}

}  // namespace magcal
