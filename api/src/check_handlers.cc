// POST /v1/sensors/{serial}/checks, POST /v1/products/{product}/checks, their GETs and
// GET /v1/checks/{id}/samples (docs/spec/api.md §11.4): an acceptance check of the current
// (or a pinned) set on 6–24 fixture poses (docs/spec/model.md §17.7), stored "as found"
// whether it passed or not, with its raw poses.

#include <limits>
#include <nlohmann/json.hpp>

#include "call.h"
#include "magcal/common/error.h"
#include "magcal/estimate/acceptance_check.h"
#include "magcal/store/store.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/validation.h"
#include "product_support.h"
#include "query.h"
#include "station_submit.h"

namespace magcal::api::detail {
namespace {

/// The set under test and what is known of its uncertainty.
struct SetUnderTest {
  std::int64_t version = 0;
  std::string source_id;  ///< the calibration or the installation it comes from
  std::string digest;
  CheckInput input;  ///< set, covariance and noise filled
};

SetUnderTest SensorSet(Services& s, const std::string& serial, std::optional<std::int64_t> v) {
  const auto set =
      v ? TimedStore(s, "find_parameters", [&] { return s.store->FindParameters(serial, *v); })
        : TimedStore(s, "find_current_parameters",
                     [&] { return s.store->FindCurrentParameters(serial); });
  if (!set) {
    throw Error(
        ErrorKind::kNotFound,
        v ? "Sensor '" + serial + "' has no parameter set version " + std::to_string(*v) + "."
          : "Sensor '" + serial + "' has no accepted parameter set to check.");
  }
  const wire::CalibrationResource r = CalibrationBehind(s, *set, "an acceptance check", "version");
  SetUnderTest out{set->version, set->calibration_id, set->digest, {}};
  out.input.set = set->parameters.model;
  if (r.quality.parameter_covariance) {
    out.input.covariance = *r.quality.parameter_covariance;
  } else if (r.quality.parameter_std) {
    out.input.covariance =
        DiagonalCovariance(r.quality.parameter_std->matrix, r.quality.parameter_std->offset);
  }
  if (r.quality.noise_model) out.input.noise = r.quality.noise_model->sensor_noise;
  return out;
}

SetUnderTest ProductSet(Services& s, const std::string& product, std::optional<std::int64_t> v) {
  const auto found =
      TimedStore(s, "find_installation", [&] { return s.store->FindInstallation(product, v); });
  if (!found) {
    throw Error(
        ErrorKind::kNotFound,
        v ? "Product '" + product + "' has no effective set version " + std::to_string(*v) + "."
          : "Product '" + product + "' has no accepted installation to check.");
  }
  SetUnderTest out{*found->version, found->id, found->parameter_digest, {}};
  out.input.set = found->effective.model;
  const nlohmann::json doc = nlohmann::json::parse(found->document);
  if (const auto it = doc.find("parameters"); it != doc.end() && it->contains("covariance")) {
    out.input.covariance = CovarianceFromJson((*it)["covariance"]);
  }
  if (const auto it = doc.find("noise"); it != doc.end() && it->is_number()) {
    out.input.noise = it->get<double>();
  }
  return out;
}

/// The request's gate overrides applied to the check's limits (422 naming a bad one).
CheckLimits CheckLimitsOf(const std::map<std::string, double>& overrides, bool csv) {
  CheckLimits l;
  const std::map<std::string, double*, std::less<>> members = {
      {"field_error", &l.max_field_error_nT},
      {"dip_error", &l.max_dip_error_deg},
      {"heading_error", &l.max_heading_error_deg},
      {"roll_error", &l.max_roll_error_deg},
      {"en", &l.max_en},
      {"coverage_factor", &l.coverage_factor}};
  ApplyNamedLimits(overrides, members, csv, "A check has no limit",
                   [&l](std::string* why) { return l.IsValid(why); });
  return l;
}

FixtureUncertainty FixtureOf(const httplib::Request& req) {
  FixtureUncertainty f;
  f.angle_std_deg = NumberParameter(req, "fixture_angle_std_deg", 0.0, "deg").value_or(0.0);
  f.total_std_nT = NumberParameter(req, "fixture_total_std_nT", 0.0, "nT").value_or(0.0);
  f.inclination_std_deg =
      NumberParameter(req, "fixture_inclination_std_deg", 0.0, "deg").value_or(0.0);
  f.declination_std_deg =
      NumberParameter(req, "fixture_declination_std_deg", 0.0, "deg").value_or(0.0);
  return f;
}

nlohmann::json FiguresJson(const CheckOutcome& o) {
  nlohmann::json figures = nlohmann::json::array();
  for (const CheckFigure& f : o.figures) {
    figures.push_back({{"name", f.name},
                       {"unit", f.unit},
                       {"rms", f.rms},
                       {"max_abs", f.max_abs},
                       {"uncertainty", f.uncertainty},
                       {"en", f.en},
                       {"absolute_limit", f.absolute_limit},
                       {"passed", f.passed},
                       {"reason", f.reason}});
  }
  return figures;
}

std::string CheckDocument(const store::NewCheck& c, const store::Assigned& a, const CheckInput& in,
                          const CheckOutcome& o, const SetUnderTest& set,
                          const SamplesSubmission& sub) {
  nlohmann::json doc = SiteJson(sub.request.site, sub.reference);
  doc["id"] = a.id;
  doc["subject"] = std::string(store::WireName(c.subject));
  doc["serial"] = c.serial;
  doc["set"] = {{"version", set.version}, {"source_id", set.source_id}, {"digest", set.digest}};
  doc["created_at"] = store::FormatTimestamp(a.created_at);
  doc["station_id"] = c.station_id;
  doc["passed"] = o.passed;
  doc["figures"] = FiguresJson(o);
  doc["reasons"] = o.reasons;
  nlohmann::json poses = nlohmann::json::array();
  for (const PoseErrors& p : o.poses) {
    poses.push_back({{"field_nT", p.field_nT},
                     {"dip_deg", p.dip_deg},
                     {"heading_deg", p.heading_deg},
                     {"roll_deg", p.roll_deg}});
  }
  doc["poses"] = std::move(poses);
  doc["fixture"] = {{"angle_std_deg", in.fixture.angle_std_deg},
                    {"total_std_nT", in.fixture.total_std_nT},
                    {"inclination_std_deg", in.fixture.inclination_std_deg},
                    {"declination_std_deg", in.fixture.declination_std_deg}};
  doc["limits"] = {{"coverage_factor", in.limits.coverage_factor},
                   {"en", in.limits.max_en},
                   {"field_error", in.limits.max_field_error_nT},
                   {"dip_error", in.limits.max_dip_error_deg},
                   {"heading_error", in.limits.max_heading_error_deg},
                   {"roll_error", in.limits.max_roll_error_deg}};
  doc["samples"] = "/v1/checks/" + a.id + "/samples";
  return wire::Dump(doc);
}

std::string CheckedSerial(Call& call) {
  std::string serial = call.PathParam(0);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  return serial;
}

void SubmitCheck(Call& call, store::CheckSubject subject) {
  Services& s = call.services;
  const std::string serial = CheckedSerial(call);
  const std::optional<std::int64_t> version = VersionParameter(call.req, "version");
  SamplesSubmission sub = ReadSamplesSubmission(call);
  SetUnderTest set = subject == store::CheckSubject::kSensor ? SensorSet(s, serial, version)
                                                             : ProductSet(s, serial, version);
  CheckInput& in = set.input;
  in.fixture = FixtureOf(call.req);
  in.limits = CheckLimitsOf(sub.request.gate_overrides, sub.media == "text/csv");
  in.site = sub.reference.field;
  in.poses = PosesFromTable(sub.request.table);
  const CheckOutcome o = RunAcceptanceCheck(in);
  call.state.Step("solve");
  store::NewCheck c{subject,
                    serial,
                    set.version,
                    o.passed,
                    BoundStation(call, sub.request.station_id),
                    {sub.media, "", std::move(sub.body)}};
  const auto render = [&](const store::NewCheck& x, const store::Assigned& a) {
    return CheckDocument(x, a, in, o, set, sub);
  };
  const store::CheckRecord stored =
      TimedStore(s, "add_check", [&] { return s.store->AddCheck(c, render); });
  call.state.Step("store");
  SendJson(call.res, 201, stored.document);
  call.res.set_header(
      "Location",
      std::string(subject == store::CheckSubject::kSensor ? "/v1/sensors/" : "/v1/products/") +
          serial + "/checks");
}

void ListChecks(Call& call, store::CheckSubject subject) {
  Services& s = call.services;
  const std::string serial = CheckedSerial(call);
  WithQueryErrors([&] {
    RequireKnownParameters(call.req, {"limit"});
    return 0;
  });
  const int limit = LimitParameter(call.req);
  const auto list =
      TimedStore(s, "list_checks", [&] { return s.store->ListChecks(subject, serial, limit); });
  std::vector<std::string> docs;
  for (const auto& c : list) docs.push_back(c.document);
  SendJson(call.res, 200, ItemsBody(docs));
  call.res.set_header("Cache-Control", "no-cache");
}

}  // namespace

void HandleSubmitSensorCheck(Call& call) { SubmitCheck(call, store::CheckSubject::kSensor); }
void HandleSubmitProductCheck(Call& call) { SubmitCheck(call, store::CheckSubject::kProduct); }
void HandleListSensorChecks(Call& call) { ListChecks(call, store::CheckSubject::kSensor); }
void HandleListProductChecks(Call& call) { ListChecks(call, store::CheckSubject::kProduct); }

void HandleGetCheckSamples(Call& call) {
  Services& s = call.services;
  const std::string id = call.PathParam(0);
  auto raw = TimedStore(s, "find_check_samples", [&] { return s.store->FindCheckSamples(id); });
  if (!raw) throw Error(ErrorKind::kNotFound, "There is no check with id '" + id + "'.");
  SendJson(call.res, 200, std::move(raw->bytes), raw->content_type);
  call.res.set_header("Cache-Control", "private, max-age=31536000, immutable");
}

}  // namespace magcal::api::detail
