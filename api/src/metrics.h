#pragma once
// The service's Prometheus metrics on prometheus-cpp's core library (Registry,
// Family, Counter, Histogram, TextSerializer): request counts and latency
// histograms by route and status, calibrations accepted/rejected by method,
// solve and database time. /metrics stays a route of ours on cpp-httplib, so
// prometheus-cpp's pull library (its own civetweb server) is not used.
// Every member is thread-safe (prometheus-cpp's families and metrics lock themselves).

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <string>
#include <string_view>

namespace magcal::api::detail {

class Metrics {
 public:
  Metrics();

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
  prometheus::Registry registry_;
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& request_seconds_;
  prometheus::Family<prometheus::Counter>& calibrations_;
  prometheus::Family<prometheus::Histogram>& solve_seconds_;
  prometheus::Family<prometheus::Histogram>& database_seconds_;
};

}  // namespace magcal::api::detail
