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

}  // namespace magcal
