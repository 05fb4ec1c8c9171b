#pragma once
// The sample table of a calibration run (docs/spec/api.md "samples"): one row per
// sample, each tagged with the segment (sweep or static set) it belongs to.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <span>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace magcal {

/// What a segment of the protocol is (docs/spec/api.md `kind`).
enum class SegmentKind { kRollSweep, kYawSweep, kPitchSweep, kStatic };
/// Whether a segment may be used to estimate, or only to evaluate (docs/spec/api.md `role`).
enum class SegmentRole { kFit, kValidate };

std::string_view ToString(SegmentKind kind);
std::string_view ToString(SegmentRole role);
std::optional<SegmentKind> ParseSegmentKind(std::string_view text);
std::optional<SegmentRole> ParseSegmentRole(std::string_view text);

/// One segment: a sweep is one setting of the fixed angles and one or more
/// full turns of the swept angle; a static segment is a set of fixed attitudes.
struct Segment {
  int id = 0;
  SegmentKind kind = SegmentKind::kStatic;
  SegmentRole role = SegmentRole::kFit;
};

/// One sample. Angles are turntable commands/encoder readings in degrees
/// (docs/spec/model.md §2.1: yaw β about the vertical, pitch α, roll γ about the nose).
/// `v` is the raw three-axis output in the table's output unit.
struct Sample {
  int segment = 0;
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
};

/// A whole run. When `attitudes_known` is false the angle columns are absent
/// (a hand-turned sensor) and only attitude-free estimators apply.
struct SampleTable {
  std::vector<Segment> segments;
  std::vector<Sample> rows;
  bool attitudes_known = true;
  /// The sensor's temperature at each row, °C (docs/spec/api.md `temperature_C`): a
  /// column of its own, empty when the run did not record one, else one value per
  /// row (so a table without it costs nothing and its rows keep their layout).
  std::vector<double> temperature_C;

  /// The segment with this id, or nullptr.
  [[nodiscard]] const Segment* FindSegment(int id) const;
  /// Each segment's position in `segments`, by id (for a pass over many rows).
  [[nodiscard]] std::unordered_map<int, std::size_t> SegmentPositions() const;
};

/// The temperatures a calibration saw over some of its rows, °C
/// (docs/spec/model.md §18.1).
struct TemperatureStats {
  double min_C = 0.0;
  double mean_C = 0.0;
  double max_C = 0.0;
  std::size_t samples = 0;  ///< rows with a temperature
  friend bool operator==(const TemperatureStats&, const TemperatureStats&) = default;
};

/// min/mean/max of table.temperature_C over `rows`; std::nullopt when the table
/// carries no temperatures or `rows` is empty.
std::optional<TemperatureStats> TemperatureOver(const SampleTable& table,
                                                std::span<const std::size_t> rows);

}  // namespace magcal
