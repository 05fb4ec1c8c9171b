// Shared parts of the product routes (product_support.h).

#include "product_support.h"

#include <cmath>
#include <limits>

#include "body.h"
#include "magcal/api/problem.h"
#include "magcal/common/error.h"
#include "magcal/geomag/site_inputs.h"
#include "query.h"

namespace magcal::api::detail {
namespace {

constexpr const char* kSamplesJson = "application/json";
constexpr const char* kSamplesCsv = "text/csv";

service::ReferenceSpec SpecOf(const wire::ReferenceSpec& r) {
  service::ReferenceSpec spec;
  if (r.model) {
    spec.model = ParseGeomagModelName(*r.model);
  } else {
    spec.model.reset();
  }
  spec.total_nT = r.total_nT;
  spec.inclination_deg = r.inclination_deg;
  spec.declination_deg = r.declination_deg;
  return spec;
}

}  // namespace

SamplesSubmission ReadSamplesSubmission(Call& call) {
  SamplesSubmission out;
  out.media = MediaType(call.req);
  if (out.media != kSamplesJson && out.media != kSamplesCsv) {
    throw HttpError(HttpFailure::kUnsupportedMediaType,
                    "Content-Type must be application/json or text/csv, got '" +
                        call.req.get_header_value("Content-Type") + "'.");
  }
  out.body = ReadBody(call);
  call.state.Step("receive");
  if (out.media == kSamplesJson) {
    out.request = wire::ParseCalibrationJson(out.body);
  } else {
    wire::QueryParams q;
    for (const auto& [k, v] : call.req.params) q.emplace(k, v);
    out.request = wire::ParseCalibrationCsv(out.body, q);
  }
  call.state.Step("parse");
  const auto resolve = [&](const std::string& site, const std::string& reference) {
    return service::ResolveReference(*call.services.field_model, out.request.site,
                                     SpecOf(out.request.reference), out.request.yaw_zero, site,
                                     reference);
  };
  out.reference = out.media == kSamplesJson ? resolve("/site", "/reference")
                                            : WithQueryErrors([&] { return resolve("", ""); });
  return out;
}

std::optional<double> NumberParameter(const httplib::Request& req, std::string_view name,
                                      double min, std::string_view unit) {
  const auto text = Parameter(req, name);
  if (!text) return std::nullopt;
  return WithQueryErrors([&] {
    const double v = ParseNumberParameter(name, *text, unit);
    if (!std::isfinite(v) || v < min) {
      throw Error(ErrorKind::kUnprocessable,
                  "Query parameter '" + std::string(name) +
                      "' must be a finite number of at least " + std::to_string(min) + ", got '" +
                      *text + "'.",
                  "/" + std::string(name));
    }
    return v;
  });
}

std::optional<std::int64_t> VersionParameter(const httplib::Request& req, std::string_view name) {
  const auto text = Parameter(req, name);
  if (!text) return std::nullopt;
  return WithQueryErrors([&] {
    return static_cast<std::int64_t>(
        ParseIntegerParameter(name, *text, 1, std::numeric_limits<std::int64_t>::max()));
  });
}

int LimitParameter(const httplib::Request& req) {
  const auto text = Parameter(req, "limit");
  if (!text) return 50;
  return WithQueryErrors(
      [&] { return static_cast<int>(ParseIntegerParameter("limit", *text, 1, 1000)); });
}

void ApplyNamedLimits(const std::map<std::string, double>& overrides,
                      const std::map<std::string, double*, std::less<>>& members, bool csv,
                      const std::string& unknown, const std::function<bool(std::string*)>& valid) {
  std::string names;
  for (const auto& [name, member] : members) names += (names.empty() ? "" : ", ") + name;
  wire::ErrorCollector errors;
  for (const auto& [name, limit] : overrides) {
    const auto it = members.find(name);
    if (it != members.end()) {
      *it->second = limit;
      continue;
    }
    const std::string why = unknown + " '" + name + "'; there are " + names + ".";
    if (csv) {
      errors.Parameter("gate." + name, why, false);
    } else {
      errors.Unusable("/gates/" + wire::EscapePointerToken(name), why);
    }
  }
  std::string why;
  if (errors.empty() && !valid(&why)) errors.Unusable(csv ? "" : "/gates", why);
  errors.ThrowIfAny();
}

std::optional<ParameterCovariance> CovarianceFromJson(const nlohmann::json& doc) {
  if (!doc.is_array() || doc.size() != 12) return std::nullopt;
  ParameterCovariance c;
  for (int r = 0; r < 12; ++r) {
    const nlohmann::json& row = doc[static_cast<std::size_t>(r)];
    if (!row.is_array() || row.size() != 12) return std::nullopt;
    for (int k = 0; k < 12; ++k) {
      const nlohmann::json& x = row[static_cast<std::size_t>(k)];
      if (!x.is_number()) return std::nullopt;
      c(r, k) = x.get<double>();
    }
  }
  return c;
}

nlohmann::json GatesJson(const std::vector<Gate>& gates) {
  nlohmann::json out = nlohmann::json::array();
  for (const Gate& g : gates) {
    out.push_back({{"name", g.name},
                   {"passed", g.passed},
                   {"judged", g.judged},
                   {"value", g.value},
                   {"limit", g.limit},
                   {"reason", g.reason}});
  }
  return out;
}

nlohmann::json SiteJson(const Site& site, const ReferenceFieldUsed& f) {
  return {{"site",
           {{"latitude_deg", site.latitude_deg},
            {"longitude_deg", site.longitude_deg},
            {"altitude_m", site.altitude_m},
            {"date", site.date}}},
          {"reference_field", wire::ToJson(f)}};
}

std::string ItemsBody(const std::vector<std::string>& documents) {
  std::string body = "{\"items\":[";
  for (std::size_t i = 0; i < documents.size(); ++i) {
    if (i > 0) body += ',';
    body += documents[i];
  }
  return body + "]}";
}

wire::CalibrationResource CalibrationBehind(Services& s, const store::ParameterSetVersion& set,
                                            std::string_view use, std::string_view pin_parameter) {
  if (!set.temperature.empty()) {
    throw Error(ErrorKind::kConflict,
                "Version " + std::to_string(set.version) + " of sensor '" + set.serial +
                    "' is a thermal parameter set (a model across a temperature range, "
                    "docs/spec/api.md §10), and " +
                    std::string(use) +
                    " judges one temperature's set: name a plain factory version with ?" +
                    std::string(pin_parameter) + "=N (one of its plateau calibrations, say).");
  }
  const auto record = TimedStore(s, "find_calibration",
                                 [&] { return s.store->FindCalibration(set.calibration_id); });
  if (!record) throw Error(ErrorKind::kInternal, "a parameter set without its calibration");
  return wire::ParseCalibrationResource(record->document);
}

}  // namespace magcal::api::detail
