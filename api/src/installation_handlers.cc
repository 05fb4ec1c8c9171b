// POST /v1/products/{product}/installations, GET /v1/products/{product}/installations[/{version}],
// GET /v1/installations/{id}/samples (docs/spec/api.md §11.1, §11.2): the host's soft and hard
// iron fitted on top of a factory set of the sensor (docs/spec/model.md §17), stored
// accepted (a new version of the product's effective set) or rejected with its gates.

#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "call.h"
#include "magcal/common/error.h"
#include "magcal/estimate/installation.h"
#include "magcal/store/store.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/validation.h"
#include "product_support.h"
#include "query.h"
#include "station_submit.h"

namespace magcal::api::detail {
namespace {

/// The factory set an installation starts from, and what its calibration says of it.
struct Factory {
  store::ParameterSetVersion set;
  FactorySet core;
};

Factory LoadFactory(Services& s, const std::string& sensor, std::optional<std::int64_t> version) {
  const auto summary = TimedStore(s, "find_sensor", [&] { return s.store->FindSensor(sensor); });
  if (!summary) {
    throw Error(ErrorKind::kNotFound, "Sensor '" + sensor +
                                          "' has no stored calibration: an installation starts "
                                          "from a factory set of the sensor.");
  }
  auto set = version ? TimedStore(s, "find_parameters",
                                  [&] { return s.store->FindParameters(sensor, *version); })
                     : TimedStore(s, "find_current_parameters",
                                  [&] { return s.store->FindCurrentParameters(sensor); });
  if (!set && version) {
    throw Error(ErrorKind::kNotFound,
                "Sensor '" + sensor + "' has no factory version " + std::to_string(*version) +
                    (summary->current_version ? " (its versions are 1 to " +
                                                    std::to_string(*summary->current_version) + ")."
                                              : " (none of its calibrations was accepted)."));
  }
  if (!set) {
    throw Error(ErrorKind::kConflict,
                "Sensor '" + sensor + "' has no accepted factory calibration (its " +
                    std::to_string(summary->calibration_count) +
                    " were all rejected): calibrate it at the factory first.");
  }
  const wire::CalibrationResource r =
      CalibrationBehind(s, *set, "an installation", "factory_version");
  Factory f{std::move(*set), {}};
  f.core.model = f.set.parameters.model;
  if (r.quality.parameter_std) {
    f.core.matrix_std = r.quality.parameter_std->matrix;
    f.core.offset_std = r.quality.parameter_std->offset;
  }
  if (r.quality.noise_model) f.core.noise = r.quality.noise_model->sensor_noise;
  return f;
}

/// The request's gate overrides applied to the installation's limits (422 naming a bad one).
InstallationLimits InstallationLimitsOf(const std::map<std::string, double>& overrides, bool csv) {
  InstallationLimits l;
  const std::map<std::string, double*, std::less<>> members = {
      {"field_magnitude", &l.max_field_magnitude_deviation_nT},
      {"coverage", &l.min_sphere_coverage},
      {"conditioning", &l.min_conditioning},
      {"residual_rms", &l.max_residual_ratio},
      {"parameter_std", &l.max_relative_parameter_std},
      {"installation_effect", &l.max_installation_effect_nT}};
  ApplyNamedLimits(overrides, members, csv, "An installation has no gate",
                   [&l](std::string* why) { return l.IsValid(why); });
  return l;
}

nlohmann::json HostJson(const InstallationOutcome& o) {
  if (!o.estimate) return nullptr;
  const InstallationEstimate& e = *o.estimate;
  nlohmann::json host = {{"soft_iron", MatrixJson(e.soft_iron)},
                         {"hard_iron_nT", VectorJson(e.hard_iron_nT)},
                         {"soft_iron_std", MatrixJson(e.soft_iron_std)},
                         {"hard_iron_std_nT", VectorJson(e.hard_iron_std_nT)},
                         {"rotation_deg", nullptr}};
  if (e.rotation_deg) host["rotation_deg"] = *e.rotation_deg;
  return host;
}

std::string InstallationDocument(const store::NewInstallation& n, const store::Assigned& a,
                                 const InstallationOutcome& o, const Factory& f,
                                 const SamplesSubmission& sub, const std::string& digest) {
  nlohmann::json doc = SiteJson(sub.request.site, sub.reference);
  doc["id"] = a.id;
  doc["product_serial"] = n.product_serial;
  doc["version"] = a.version ? nlohmann::json(*a.version) : nlohmann::json(nullptr);
  doc["status"] = std::string(store::WireName(n.status));
  doc["created_at"] = store::FormatTimestamp(a.created_at);
  doc["station_id"] = n.station_id;
  doc["factory"] = {{"sensor_serial", n.sensor_serial},
                    {"calibration_id", n.factory_calibration_id},
                    {"version", n.factory_version},
                    {"digest", f.set.digest}};
  doc["attitudes_known"] = o.attitudes_known;
  doc["host"] = HostJson(o);
  nlohmann::json p = {
      {"unit", n.effective.unit},
      {"matrix", MatrixJson(n.effective.model.matrix)},
      {"offset", VectorJson(n.effective.model.offset)},
      {"digest", digest.empty() ? nlohmann::json(nullptr) : nlohmann::json(digest)}};
  if (o.estimate) {
    p["matrix_std"] = MatrixJson(o.estimate->effective_matrix_std);
    p["offset_std"] = VectorJson(o.estimate->effective_offset_std);
    p["covariance"] = CovarianceJson(o.estimate->effective_covariance);
  }
  doc["parameters"] = std::move(p);
  doc["noise"] = f.core.noise ? nlohmann::json(*f.core.noise) : nlohmann::json(nullptr);
  doc["quality"] = {
      {"passed", n.status == store::CalibrationStatus::kAccepted},
      {"gates", GatesJson(o.quality.gates)},
      {"reasons", o.quality.reasons},
      {"field_nT", o.field_nT},
      {"samples", o.samples},
      {"residual_rms", o.estimate ? nlohmann::json(o.estimate->residual_rms) : nullptr},
      {"iterations", o.estimate ? o.estimate->iterations : 0}};
  doc["samples"] = "/v1/installations/" + a.id + "/samples";
  return wire::Dump(doc);
}

bool SurveyedOnly(const httplib::Request& req) {
  const auto v = Parameter(req, "field_magnitude");
  if (!v || *v == "site") return false;
  if (*v == "surveyed") return true;
  throw wire::ValidationError(
      {{"", "Query parameter 'field_magnitude' must be site or surveyed, got '" + *v + "'.",
        "field_magnitude", true}},
      0);
}

std::string ValidProduct(Call& call) {
  std::string serial = call.PathParam(0);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  return serial;
}

}  // namespace

void HandleSubmitInstallation(Call& call) {
  Services& s = call.services;
  const std::string product = ValidProduct(call);
  const auto sensor = Parameter(call.req, "sensor_serial");
  if (!sensor) {
    throw wire::ValidationError(
        {{"", "Query parameter 'sensor_serial' (the sensor installed) is required.",
          "sensor_serial", true}},
        0);
  }
  WithQueryErrors([&] {
    try {
      wire::ValidateSerial(*sensor);
    } catch (const Error& e) {
      throw Error(e.kind(), e.what(), "/sensor_serial");
    }
    return 0;
  });
  const std::optional<std::int64_t> version = VersionParameter(call.req, "factory_version");
  SamplesSubmission sub = ReadSamplesSubmission(call);
  const Factory factory = LoadFactory(s, *sensor, version);
  InstallationInput in;
  in.factory = factory.core;
  in.table = std::move(sub.request.table);
  in.reference = sub.reference.field;
  if (sub.reference.total_from_scalar) in.total_nT = sub.reference.total_nT;
  // ?field_magnitude=surveyed: |B| only from a surveyed F, never the site model's (indoors,
  // near steel); attitude-free without one, nothing can be fitted (the field_magnitude gate).
  if (SurveyedOnly(call.req) && !in.table.attitudes_known) in.reference.reset();
  in.limits = InstallationLimitsOf(sub.request.gate_overrides, sub.media == "text/csv");
  const InstallationOutcome o = FitInstallation(in);
  call.state.Step("solve");

  store::NewInstallation n;
  n.product_serial = product;
  n.sensor_serial = *sensor;
  n.factory_calibration_id = factory.set.calibration_id;
  n.factory_version = factory.set.version;
  n.status = o.quality.passed && o.estimate ? store::CalibrationStatus::kAccepted
                                            : store::CalibrationStatus::kRejected;
  n.station_id = BoundStation(call, sub.request.station_id);
  n.effective = {factory.set.parameters.unit, factory.set.parameters.model};
  if (o.estimate) {
    n.soft_iron = o.estimate->soft_iron;
    n.hard_iron_nT = o.estimate->hard_iron_nT;
    n.effective.model = o.estimate->effective;
  }
  n.samples = {sub.media, "", std::move(sub.body)};
  const auto render = [&](const store::NewInstallation& x, const store::Assigned& a) {
    store::RenderedCalibration r;
    if (a.version) {
      r.parameter_digest = wire::ParameterDigest(wire::MakeParameterSet(
          x.product_serial, *a.version, a.id, store::FormatTimestamp(a.created_at),
          x.effective.unit, x.effective.model.matrix, x.effective.model.offset));
    }
    r.document = InstallationDocument(x, a, o, factory, sub, r.parameter_digest);
    return r;
  };
  const store::InstallationRecord stored =
      TimedStore(s, "add_installation", [&] { return s.store->AddInstallation(n, render); });
  call.state.Step("store");
  SendJson(call.res, 201, stored.document);
  call.res.set_header("Location",
                      "/v1/products/" + product + "/installations" +
                          (stored.version ? "/" + std::to_string(*stored.version) : ""));
}

void HandleListInstallations(Call& call) {
  Services& s = call.services;
  const std::string product = ValidProduct(call);
  WithQueryErrors([&] {
    RequireKnownParameters(call.req, {"limit"});
    return 0;
  });
  const int limit = LimitParameter(call.req);
  const auto list = TimedStore(s, "list_installations",
                               [&] { return s.store->ListInstallations(product, limit); });
  if (list.empty())
    throw Error(ErrorKind::kNotFound, "No installation of product '" + product + "' is stored.");
  std::vector<std::string> docs;
  for (const auto& i : list) docs.push_back(i.document);
  SendJson(call.res, 200, ItemsBody(docs));
  call.res.set_header("Cache-Control", "no-cache");
}

void HandleGetInstallation(Call& call) {
  Services& s = call.services;
  const std::string product = ValidProduct(call);
  const std::int64_t version = WithQueryErrors([&] {
    return static_cast<std::int64_t>(ParseIntegerParameter(
        "version", call.PathParam(1), 1, std::numeric_limits<std::int64_t>::max()));
  });
  const auto found = TimedStore(s, "find_installation",
                                [&] { return s.store->FindInstallation(product, version); });
  if (!found) {
    throw Error(ErrorKind::kNotFound, "Product '" + product + "' has no installation version " +
                                          std::to_string(version) + ".");
  }
  SendJson(call.res, 200, found->document);
  call.res.set_header("Cache-Control", "private, max-age=31536000, immutable");
}

void HandleGetInstallationSamples(Call& call) {
  Services& s = call.services;
  const std::string id = call.PathParam(0);
  auto raw = TimedStore(s, "find_installation_samples",
                        [&] { return s.store->FindInstallationSamples(id); });
  if (!raw) throw Error(ErrorKind::kNotFound, "There is no installation with id '" + id + "'.");
  SendJson(call.res, 200, std::move(raw->bytes), raw->content_type);
  call.res.set_header("Cache-Control", "private, max-age=31536000, immutable");
}

}  // namespace magcal::api::detail
