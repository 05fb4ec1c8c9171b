#include "acquisition_checks.h"

#include <algorithm>
#include <array>
#include <bitset>
#include <cmath>
#include <cstdio>
#include <string>
#include <unordered_map>

#include "magcal/common/error.h"
#include "magcal/estimate/fit_data.h"

namespace magcal::detail {

/// A clipped output repeats its rail value: count, per axis and end, the
/// samples within 0.001 σ of the extreme (one sample for noisy, unclipped data).
void FindFlatExtremes(const SampleTable& table, double noise_estimate, GateInputs& gi) {
  if (table.rows.empty()) return;
  // Two passes over the rows for the three axes (the extremes, then the counts).
  Eigen::Vector3d lo = table.rows.front().v, hi = lo;
  for (const Sample& s : table.rows) {
    for (int axis = 0; axis < 3; ++axis) {
      lo(axis) = std::min(lo(axis), s.v(axis));
      hi(axis) = std::max(hi(axis), s.v(axis));
    }
  }
  const double tol = 1e-3 * noise_estimate;
  std::size_t n_lo[3] = {0, 0, 0}, n_hi[3] = {0, 0, 0};
  for (const Sample& s : table.rows) {
    for (int axis = 0; axis < 3; ++axis) {
      n_lo[axis] += s.v(axis) <= lo(axis) + tol ? 1U : 0U;
      n_hi[axis] += s.v(axis) >= hi(axis) - tol ? 1U : 0U;
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    for (const bool high : {false, true}) {
      const std::size_t n = high ? n_hi[axis] : n_lo[axis];
      if (n > gi.flat_extreme_samples) {
        gi.flat_extreme_samples = n;
        gi.flat_extreme_axis = axis;
        gi.flat_extreme_high = high;
      }
    }
  }
}

/// Distinct levels of each output over the run, for the channels gate. Without
/// attitudes a dead output leaves the samples on a plane, which fixes no ellipsoid
/// and so no calibration to store: refused, naming the output.
void CheckChannels(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                   const std::vector<std::size_t>& validate_rows, Method method, GateInputs& gi) {
  std::vector<std::size_t> all = fit_rows;
  all.insert(all.end(), validate_rows.begin(), validate_rows.end());
  const auto cap = static_cast<std::size_t>(std::ceil(in.limits.min_channel_levels));
  const ChannelLevels levels = CountChannelLevels(in.table, all, cap);
  gi.channel_levels = levels.levels;
  gi.channel_first_value = levels.first;
  if (method != Method::kEllipsoid) return;
  for (std::size_t a = 0; a < 3; ++a) {
    if (static_cast<double>(levels.levels[a]) >= in.limits.min_channel_levels) continue;
    throw Error(
        ErrorKind::kUnprocessable,
        std::string("the ") + "XYZ"[a] + " output takes " +
            (levels.levels[a] <= 1 ? std::string("one value")
                                   : std::to_string(levels.levels[a]) + " distinct values") +
            " over the run: it does not respond to the field (a disconnected, stuck or broken "
            "channel), and without turntable attitudes no calibration can be made; check the "
            "channel and repeat the run");
  }
}

namespace {

/// What one angle of one segment covers: its 1° cells of the circle, its lowest and highest
/// reading (bounded memory whatever the number of rows).
struct AngleCover {
  std::bitset<360> cells;
  double lo = HUGE_VAL, hi = -HUGE_VAL;

  void Add(double deg) {
    double wrapped = std::fmod(deg, 360.0);
    if (wrapped < 0.0) wrapped += 360.0;
    cells.set(std::min<std::size_t>(static_cast<std::size_t>(wrapped), 359));
    lo = std::min(lo, deg);
    hi = std::max(hi, deg);
  }
  /// The arc it turns through: 360° minus its widest run of empty cells (to 1°), and never
  /// more than its readings' own range.
  [[nodiscard]] double SpanDeg() const {
    if (cells.none()) return 0.0;
    std::size_t widest = 0, run = 0;
    for (std::size_t i = 0; i < 720; ++i) {  // twice round: a gap may wrap past 0°
      run = cells[i % 360] ? 0 : run + 1;
      widest = std::max(widest, std::min<std::size_t>(run, 360));
    }
    const double arc = std::max(0.0, 360.0 - static_cast<double>(widest) - 1.0);
    return std::min(arc, hi - lo);
  }
};

constexpr std::array<const char*, 3> kAngleColumns = {"yaw_deg", "pitch_deg", "roll_deg"};

std::size_t SweptAngle(SegmentKind kind) {
  return kind == SegmentKind::kYawSweep ? 0 : kind == SegmentKind::kPitchSweep ? 1 : 2;
}

std::string Degrees(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f°", value);
  return buf;
}

std::string NotTurning(const Segment& seg, const std::array<AngleCover, 3>& cover,
                       std::size_t others) {
  const std::size_t swept = SweptAngle(seg.kind);
  const AngleCover& c = cover[swept];
  std::string out = "segment " + std::to_string(seg.id) + " is a " +
                    std::string(ToString(seg.kind)) + ", but its " + kAngleColumns[swept] +
                    " stays between " + Degrees(c.lo) + " and " + Degrees(c.hi);
  std::size_t turning = swept;
  for (std::size_t a = 0; a < 3; ++a) {
    if (a != swept && cover[a].SpanDeg() >= kSweepThatTurnsDeg &&
        (turning == swept || cover[a].SpanDeg() > cover[turning].SpanDeg())) {
      turning = a;
    }
  }
  if (turning != swept) {
    out += " while its " + std::string(kAngleColumns[turning]) + " turns through " +
           Degrees(cover[turning].SpanDeg()) + ": the " + kAngleColumns[turning] + " and " +
           kAngleColumns[swept] +
           " columns look swapped (check the column order against the turntable's axes), or "
           "the segment's kind is wrong";
  } else {
    out += " and none of its angles turns: the " + std::string(kAngleColumns[swept]) +
           " encoder reads nothing, or the segment is a static one (declare it `static`)";
  }
  if (others > 0) out += "; " + std::to_string(others) + " more sweep segments are like it";
  return out;
}

}  // namespace

void CheckSweepsTurn(const SampleTable& table) {
  if (!table.attitudes_known) return;
  const std::unordered_map<int, std::size_t> index = table.SegmentPositions();
  std::vector<std::array<AngleCover, 3>> cover(table.segments.size());
  for (const Sample& s : table.rows) {
    const auto it = index.find(s.segment);
    if (it == index.end() || table.segments[it->second].kind == SegmentKind::kStatic) continue;
    auto& c = cover[it->second];
    c[0].Add(s.yaw_deg);
    c[1].Add(s.pitch_deg);
    c[2].Add(s.roll_deg);
  }
  const Segment* first = nullptr;
  std::size_t others = 0, first_index = 0;
  for (std::size_t i = 0; i < table.segments.size(); ++i) {
    const Segment& seg = table.segments[i];
    if (seg.kind == SegmentKind::kStatic || cover[i][0].cells.none()) continue;
    if (cover[i][SweptAngle(seg.kind)].SpanDeg() >= kSweepThatDoesNotTurnDeg) continue;
    if (first == nullptr) {
      first = &seg;
      first_index = i;
    } else {
      ++others;
    }
  }
  if (first != nullptr) {
    throw Error(ErrorKind::kUnprocessable, NotTurning(*first, cover[first_index], others));
  }
}

}  // namespace magcal::detail
