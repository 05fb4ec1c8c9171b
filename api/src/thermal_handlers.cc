// POST /v1/sensors/{serial}/thermal-models (docs/spec/api.md §10): a thermal model of the
// sensor fitted across stored plateau calibrations (docs/spec/model.md §18), answered with
// its verdict. A model that passes is stored as a thermal parameter set, the sensor's next
// version and its current set (201); one that fails, or any with "dry_run": true, is only
// answered (200) and the current set stays as it was.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "call.h"
#include "magcal/common/error.h"
#include "magcal/estimate/thermal_fit.h"
#include "magcal/store/store.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/validation.h"
#include "thermal_route.h"

namespace magcal::api::detail {
namespace {

constexpr std::size_t kMaxPlateaus = 50;

/// Plateau `k` of the body: a stored, accepted calibration of `serial` with temperatures and
/// a covariance; every other case is reported at /calibrations/k and yields none.
std::optional<PlateauCalibration> Plateau(Services& s, const std::string& serial,
                                          const std::string& id, const std::string& at,
                                          wire::ErrorCollector& errors, std::string& unit) {
  const auto record =
      TimedStore(s, "find_calibration", [&] { return s.store->FindCalibration(id); });
  const char* why = nullptr;
  std::string owner;
  wire::CalibrationResource r;
  if (!record) {
    why = "does not exist";
  } else if (record->serial != serial) {
    owner = record->serial;
    why = "is a calibration of another sensor";
  } else if (record->status != store::CalibrationStatus::kAccepted) {
    why = "was rejected, so it cannot be a plateau";
  } else {
    r = wire::ParseCalibrationResource(record->document);
    if (!r.temperature)
      why = "recorded no temperature (its samples had no temperature_C column)";
    else if (!r.quality.parameter_covariance || !r.quality.noise_model)
      why = "has no parameter covariance (stored before it was kept, or by a method without one)";
  }
  if (why != nullptr) {
    errors.Unusable(at, "Calibration " + id + " " + why +
                            (owner.empty() ? "" : " (" + owner + ")") + "; a thermal model of " +
                            serial + " takes its own accepted plateau calibrations.");
    return std::nullopt;
  }
  if (!unit.empty() && r.parameters.unit != unit) {
    errors.Unusable(at, "Calibration " + id + " is in " + r.parameters.unit + ", plateau 0 in " +
                            unit + "; a thermal model takes plateaus of one output unit.");
    return std::nullopt;
  }
  unit = r.parameters.unit;
  PlateauCalibration p;
  p.id = id;
  p.temperature_C = r.temperature->mean_C;
  p.min_C = r.temperature->min_C;
  p.max_C = r.temperature->max_C;
  p.model.matrix = r.parameters.matrix;
  p.model.offset = r.parameters.offset;
  p.covariance = *r.quality.parameter_covariance;
  p.noise_nT = r.quality.noise_model->sensor_noise / p.model.matrix.rowwise().norm().mean();
  p.field_nT = r.reference_field.total_nT;
  return p;
}

}  // namespace

ThermalFitOptions ThermalOptionsOf(const nlohmann::json& doc, wire::ErrorCollector& errors) {
  ThermalFitOptions o;
  auto number = [&](const char* name, double& out) {
    if (!doc.contains(name)) return false;
    if (!doc[name].is_number()) {
      errors.Malformed(std::string("/") + name, std::string(name) + " must be a number.");
      return false;
    }
    out = doc[name].get<double>();
    return true;
  };
  if (!number("t0_C", o.t0_C)) {
    if (!doc.contains("t0_C"))
      errors.Malformed("/t0_C", "t0_C, the reference temperature, is required.");
  }
  number("min_plateau_separation_C", o.min_plateau_separation_C);
  if (doc.contains("order")) {
    if (doc["order"].is_number_integer())
      o.order = doc["order"].get<int>();
    else
      errors.Malformed("/order", "order must be the integer 1 or 2.");
  }
  if (doc.contains("sensor_class")) {
    const auto c = doc["sensor_class"].is_string()
                       ? ParseSensorClass(doc["sensor_class"].get<std::string>())
                       : std::nullopt;
    if (!c)
      errors.Malformed("/sensor_class", "sensor_class must be fluxgate, amr or hall.");
    else
      o.sensor_class = *c;
  }
  if (std::string why; errors.count() == 0 && !o.IsValid(&why))
    errors.Unusable("", "The options are not usable: " + why + ".");
  return o;
}

namespace {

/// The parameter set's `temperature` block of a model (docs/spec/api.md §4.3).
wire::ThermalBlock BlockOf(const calib::ThermalModel& m) {
  wire::ThermalBlock b;
  b.t0_C = m.t0_C;
  b.min_C = m.min_C;
  b.max_C = m.max_C;
  b.order = m.order;
  b.coefficients.resize(12);
  b.std.resize(12);
  for (int i = 0; i < 12; ++i) {
    for (Eigen::Index k = 0; k < m.coefficients.cols(); ++k) {
      b.coefficients[static_cast<std::size_t>(i)].push_back(m.coefficients(i, k));
      b.std[static_cast<std::size_t>(i)].push_back(m.std(i, k));
    }
  }
  return b;
}

nlohmann::json Vec3(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

nlohmann::json BlockJson(const calib::ThermalModel& m, const std::string& order_reason) {
  nlohmann::json out = wire::ToJson(BlockOf(m));
  out["order_reason"] = order_reason;
  return out;
}

nlohmann::json FitJson(const std::string& serial, const ThermalFit& f) {
  nlohmann::json gates = nlohmann::json::array();
  for (const Gate& g : f.gates) {
    gates.push_back({{"name", g.name},
                     {"passed", g.passed},
                     {"judged", g.judged},
                     {"value", g.value},
                     {"limit", g.limit},
                     {"reason", g.reason}});
  }
  nlohmann::json lopo = nlohmann::json::array();
  for (const LeaveOneOut& l : f.leave_one_out) {
    lopo.push_back({{"calibration_id", l.id},
                    {"temperature_C", l.temperature_C},
                    {"d2", l.d2},
                    {"max_normalised_error", l.max_normalised_error},
                    {"field_error_nT", l.field_error_nT},
                    {"field_error_ratio", l.field_error_ratio}});
  }
  const calib::ThermalModel& m = f.model;
  return {{"serial", serial},
          {"passed", f.passed},
          {"temperature", BlockJson(m, f.order_reason)},
          {"tempcos",
           {{"gain_ppm_per_C", Vec3(f.gain_tempco_ppm_per_C)},
            {"offset_nT_per_C", Vec3(f.offset_tempco_nT_per_C)}}},
          {"leave_one_out", lopo},
          {"plateau_residual_ratio", f.plateau_residual_ratio},
          {"gates", gates},
          {"reasons", f.reasons}};
}

/// Stores a passing fit as the sensor's next parameter-set version and answers 201 with it.
void StoreThermalSet(Call& call, const std::string& serial, const ThermalFit& fit,
                     const std::string& unit, const std::vector<std::string>& ids) {
  store::NewThermalSet set;
  set.serial = serial;
  set.parameters.unit = unit;
  set.parameters.model = FromParameterVector(fit.model.coefficients.col(0));
  set.plateau_ids = ids;
  set.request = call.req.body;
  const wire::ThermalBlock block = BlockOf(fit.model);
  const auto render = [&](const store::NewThermalSet& t, const store::Assigned& a) {
    const wire::ParameterSet p =
        wire::MakeParameterSet(serial, *a.version, a.id, store::FormatTimestamp(a.created_at), unit,
                               t.parameters.model.matrix, t.parameters.model.offset, block);
    nlohmann::json answer = FitJson(serial, fit);
    answer["id"] = a.id;
    answer["version"] = *a.version;
    answer["created_at"] = p.created_at;
    answer["status"] = "accepted";
    answer["calibrations"] = t.plateau_ids;
    answer["parameter_set"] = wire::ToJson(p);
    return store::RenderedThermalSet{wire::Dump(answer), wire::Dump(wire::ToJson(block)), p.digest};
  };
  Services& s = call.services;
  const store::ThermalSetRecord stored =
      TimedStore(s, "add_thermal_set", [&] { return s.store->AddThermalSet(set, render); });
  call.res.set_header("Location", "/v1/sensors/" + serial +
                                      "/parameters?version=" + std::to_string(stored.version));
  SendJson(call.res, 201, stored.document);
}

}  // namespace

void FitAcross(Call& call, const std::string& serial, const std::vector<std::string>& ids,
               const ThermalFitOptions& options, bool dry_run, const std::string& at) {
  wire::ErrorCollector errors;
  std::vector<PlateauCalibration> plateaus;
  std::string unit;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    if (auto p = Plateau(call.services, serial, ids[k], at + "/" + std::to_string(k), errors, unit))
      plateaus.push_back(std::move(*p));
  }
  errors.ThrowIfAny();
  // Fewer than 3 plateaus, plateaus too close, a covariance unusable: 422 naming them.
  const ThermalFit fit = FitThermalModel(plateaus, options);
  if (dry_run || !fit.passed) {
    nlohmann::json answer = FitJson(serial, fit);
    if (at != "/calibrations") answer["calibrations"] = ids;
    SendJson(call.res, 200, wire::Dump(answer));
    return;
  }
  StoreThermalSet(call, serial, fit, unit, ids);
}

void HandleFitThermalModel(Call& call) {
  const std::string serial = call.PathParam(0);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  const nlohmann::json doc = JsonBody(call, "{\"calibrations\": [\"<id>\", …], \"t0_C\": 20}");
  wire::ErrorCollector errors;
  RefuseUnknown(
      doc, {"calibrations", "t0_C", "order", "sensor_class", "min_plateau_separation_C", "dry_run"},
      errors);
  const ThermalFitOptions options = ThermalOptionsOf(doc, errors);
  bool dry_run = false;
  if (doc.contains("dry_run")) {
    if (doc["dry_run"].is_boolean())
      dry_run = doc["dry_run"].get<bool>();
    else
      errors.Malformed("/dry_run", "dry_run must be true or false.");
  }
  const nlohmann::json* ids = doc.contains("calibrations") ? &doc["calibrations"] : nullptr;
  if (ids == nullptr || !ids->is_array() || ids->size() > kMaxPlateaus) {
    errors.Malformed("/calibrations", "calibrations must be an array of at most " +
                                          std::to_string(kMaxPlateaus) + " calibration ids.");
  }
  errors.ThrowIfAny();
  std::vector<std::string> names;
  for (std::size_t k = 0; k < ids->size(); ++k) {
    if (!(*ids)[k].is_string()) {
      errors.Malformed("/calibrations/" + std::to_string(k), "A calibration id must be a string.");
      continue;
    }
    names.push_back((*ids)[k].get<std::string>());
  }
  errors.ThrowIfAny();
  FitAcross(call, serial, names, options, dry_run, "/calibrations");
}

void HandleGetThermalModel(Call& call) {
  Services& s = call.services;
  const std::string id = call.PathParam(0);
  const auto found = TimedStore(s, "find_thermal_set", [&] { return s.store->FindThermalSet(id); });
  if (!found) throw Error(ErrorKind::kNotFound, "There is no thermal model with id '" + id + "'.");
  call.state.serial = found->serial;
  SendJson(call.res, 200, found->document);
  call.res.set_header("Cache-Control", "private, max-age=31536000, immutable");
}

}  // namespace magcal::api::detail
