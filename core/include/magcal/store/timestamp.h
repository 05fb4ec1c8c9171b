#pragma once
// Points in time as the store keeps them: UTC, microsecond resolution.
// Rendered on the wire as ISO 8601 (docs/spec/api.md: "2026-12-13T08:00:00Z").

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace magcal::store {

/// A UTC instant with microsecond resolution (system clock, leap seconds ignored).
using Timestamp = std::chrono::sys_time<std::chrono::microseconds>;

/// The current UTC time, truncated to microseconds.
Timestamp Now();

/// ISO 8601 in UTC: "2026-12-13T08:00:00Z", or "2026-12-13T08:00:00.123456Z"
/// when the instant has a fractional second. Sorting the text sorts the instants
/// only within one of the two shapes; compare Timestamps, not strings.
std::string FormatTimestamp(Timestamp t);

/// Parses "YYYY-MM-DD" (midnight UTC) or "YYYY-MM-DDTHH:MM:SS[.f{1,9}](Z|±HH:MM)"
/// (fractions beyond microseconds are truncated). Returns nothing for any other text
/// or an impossible date/time (2026-02-30, 24:00:00).
std::optional<Timestamp> ParseTimestamp(std::string_view text);

/// Microseconds since 1970-01-01T00:00:00Z, and back (the stored representation).
constexpr std::int64_t ToUnixMicros(Timestamp t) { return t.time_since_epoch().count(); }
constexpr Timestamp FromUnixMicros(std::int64_t us) {
  return Timestamp(std::chrono::microseconds(us));
}

}  // namespace magcal::store
