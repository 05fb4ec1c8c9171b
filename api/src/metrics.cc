#include "metrics.h"

#include <cstdio>

namespace magcal::api::detail {
namespace {

void AppendDouble(std::string& out, double v) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.9g", v);
  out.append(buf, static_cast<std::size_t>(n));
}

}  // namespace

std::string EscapeLabel(std::string_view value) {
  std::string out;
  out.reserve(value.size());
  for (char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

void Histogram::Observe(double seconds) {
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    if (seconds <= kBounds[i]) {
      ++buckets_[i];
      break;
    }
  }
  ++count_;
  sum_ += seconds;
}

void Histogram::Render(std::string& out, std::string_view name, std::string_view labels) const {
  std::uint64_t cumulative = 0;
  const std::string sep = labels.empty() ? "" : ",";
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    cumulative += buckets_[i];
    out.append(name).append("_bucket{").append(labels).append(sep).append("le=\"");
    AppendDouble(out, kBounds[i]);
    out.append("\"} ").append(std::to_string(cumulative)).append("\n");
  }
  out.append(name).append("_bucket{").append(labels).append(sep).append("le=\"+Inf\"} ");
  out.append(std::to_string(count_)).append("\n");
  out.append(name).append("_sum");
  if (!labels.empty()) out.append("{").append(labels).append("}");
  out.append(" ");
  AppendDouble(out, sum_);
  out.append("\n");
  out.append(name).append("_count");
  if (!labels.empty()) out.append("{").append(labels).append("}");
  out.append(" ").append(std::to_string(count_)).append("\n");
}

void Metrics::ObserveRequest(std::string_view route, std::string_view method, int status,
                             double seconds) {
  auto key = std::make_tuple(std::string(route), std::string(method), status);
  std::lock_guard lock(mutex_);
  ++requests_[key];
  request_seconds_[key].Observe(seconds);
}

void Metrics::ObserveCalibration(std::string_view method, bool accepted) {
  std::lock_guard lock(mutex_);
  ++calibrations_[{std::string(method), accepted ? "accepted" : "rejected"}];
}

void Metrics::ObserveSolve(std::string_view method, double seconds) {
  std::lock_guard lock(mutex_);
  solve_seconds_[std::string(method)].Observe(seconds);
}

void Metrics::ObserveDatabase(std::string_view operation, double seconds) {
  std::lock_guard lock(mutex_);
  database_seconds_[std::string(operation)].Observe(seconds);
}

std::string Metrics::Render() const {
  std::string out;
  std::lock_guard lock(mutex_);
  out +=
      "# HELP magcal_http_requests_total HTTP requests answered, by route template, method and "
      "status.\n";
  out += "# TYPE magcal_http_requests_total counter\n";
  for (const auto& [key, n] : requests_) {
    const auto& [route, method, status] = key;
    out += "magcal_http_requests_total{route=\"" + EscapeLabel(route) + "\",method=\"" +
           EscapeLabel(method) + "\",status=\"" + std::to_string(status) + "\"} " +
           std::to_string(n) + "\n";
  }
  out +=
      "# HELP magcal_http_request_duration_seconds Time from request headers to response "
      "written.\n";
  out += "# TYPE magcal_http_request_duration_seconds histogram\n";
  for (const auto& [key, h] : request_seconds_) {
    const auto& [route, method, status] = key;
    h.Render(out, "magcal_http_request_duration_seconds",
             "route=\"" + EscapeLabel(route) + "\",method=\"" + EscapeLabel(method) +
                 "\",status=\"" + std::to_string(status) + "\"");
  }
  out += "# HELP magcal_calibrations_total Calibrations stored, by method used and status.\n";
  out += "# TYPE magcal_calibrations_total counter\n";
  for (const auto& [key, n] : calibrations_) {
    out += "magcal_calibrations_total{method=\"" + EscapeLabel(key.first) + "\",status=\"" +
           key.second + "\"} " + std::to_string(n) + "\n";
  }
  out += "# HELP magcal_solve_duration_seconds Time spent estimating one calibration.\n";
  out += "# TYPE magcal_solve_duration_seconds histogram\n";
  for (const auto& [method, h] : solve_seconds_) {
    h.Render(out, "magcal_solve_duration_seconds", "method=\"" + EscapeLabel(method) + "\"");
  }
  out += "# HELP magcal_database_duration_seconds Time spent in one store call, by operation.\n";
  out += "# TYPE magcal_database_duration_seconds histogram\n";
  for (const auto& [op, h] : database_seconds_) {
    h.Render(out, "magcal_database_duration_seconds", "operation=\"" + EscapeLabel(op) + "\"");
  }
  return out;
}

}  // namespace magcal::api::detail
