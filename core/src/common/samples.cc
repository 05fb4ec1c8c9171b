#include "magcal/common/samples.h"

#include <algorithm>

namespace magcal {

std::string_view ToString(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::kRollSweep:
      return "roll_sweep";
    case SegmentKind::kYawSweep:
      return "yaw_sweep";
    case SegmentKind::kPitchSweep:
      return "pitch_sweep";
    case SegmentKind::kStatic:
      return "static";
  }
  return "static";
}

std::string_view ToString(SegmentRole role) {
  return role == SegmentRole::kFit ? "fit" : "validate";
}

std::optional<SegmentKind> ParseSegmentKind(std::string_view text) {
  for (SegmentKind k : {SegmentKind::kRollSweep, SegmentKind::kYawSweep, SegmentKind::kPitchSweep,
                        SegmentKind::kStatic}) {
    if (ToString(k) == text) return k;
  }
  return std::nullopt;
}

std::optional<SegmentRole> ParseSegmentRole(std::string_view text) {
  if (text == "fit") return SegmentRole::kFit;
  if (text == "validate") return SegmentRole::kValidate;
  return std::nullopt;
}

const Segment* SampleTable::FindSegment(int id) const {
  auto it =
      std::find_if(segments.begin(), segments.end(), [id](const Segment& s) { return s.id == id; });
  return it == segments.end() ? nullptr : &*it;
}

std::unordered_map<int, std::size_t> SampleTable::SegmentPositions() const {
  std::unordered_map<int, std::size_t> out;
  for (std::size_t i = 0; i < segments.size(); ++i) out.emplace(segments[i].id, i);
  return out;
}

std::optional<TemperatureStats> TemperatureOver(const SampleTable& table,
                                                std::span<const std::size_t> rows) {
  if (table.temperature_C.size() != table.rows.size() || rows.empty()) return std::nullopt;
  TemperatureStats t;
  t.min_C = t.max_C = table.temperature_C[rows.front()];
  double sum = 0.0;
  for (const std::size_t i : rows) {
    const double x = table.temperature_C[i];
    t.min_C = std::min(t.min_C, x);
    t.max_C = std::max(t.max_C, x);
    sum += x;
  }
  t.samples = rows.size();
  t.mean_C = sum / static_cast<double>(rows.size());
  return t;
}

}  // namespace magcal
