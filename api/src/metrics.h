#pragma once
// Prometheus text-format metrics, hand-written (Debian 12 ships no
// prometheus-cpp): request counts and latency histograms by route and status,
// calibrations accepted/rejected by method, solve and database time.
// Every member is thread-safe.

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <tuple>

namespace magcal::api::detail {

class Histogram {
 public:
  /// Upper bounds in seconds, shared by every histogram of the service.
  static constexpr std::array<double, 14> kBounds = {
      0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0};
  void Observe(double seconds);
  /// Appends `name_bucket{labels,le=…}` lines, `_sum` and `_count`.
  void Render(std::string& out, std::string_view name, std::string_view labels) const;

 private:
  std::array<std::uint64_t, kBounds.size()> buckets_{};  // non-cumulative
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
};

class Metrics {
 public:
  /// One answered request. `route` is the OpenAPI path template or "unmatched".
  void ObserveRequest(std::string_view route, std::string_view method, int status, double seconds);
  /// One stored calibration: `method` actually used, accepted or rejected.
  void ObserveCalibration(std::string_view method, bool accepted);
  /// Time spent in the estimator for one calibration.
  void ObserveSolve(std::string_view method, double seconds);
  /// Time spent in one store call, by operation ("add_calibration", "find_parameters", …).
  void ObserveDatabase(std::string_view operation, double seconds);
  /// The whole exposition (text format 0.0.4).
  [[nodiscard]] std::string Render() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> requests_;
  std::map<std::tuple<std::string, std::string, int>, Histogram> request_seconds_;
  std::map<std::pair<std::string, std::string>, std::uint64_t> calibrations_;
  std::map<std::string, Histogram> solve_seconds_;
  std::map<std::string, Histogram> database_seconds_;
};

/// Escapes a label value for the text format (backslash, quote, newline).
std::string EscapeLabel(std::string_view value);

}  // namespace magcal::api::detail
