// POST /v1/sensors/{serial}/thermal-calibrations (docs/spec/api.md §10): every plateau of a
// thermal run in one body. Each plateau is parsed first (a malformed one stores nothing),
// then solved and stored as a calibration of its own exactly as POST …/calibrations would
// store its body, then the thermal model is fitted across them as POST …/thermal-models
// does (FitAcross), so both routes end in the same model.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "body.h"
#include "calibration_submit.h"
#include "call.h"
#include "magcal/api/problem.h"
#include "magcal/common/error.h"
#include "magcal/estimate/thermal_run.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/validation.h"
#include "thermal_route.h"

namespace magcal::api::detail {
namespace {

constexpr std::size_t kMinPlateaus = 3;
constexpr std::size_t kMaxPlateaus = 50;
/// The body is read into a JSON document (unlike §3's streamed samples): capped so that its
/// memory stays a bounded multiple of this. Larger runs take the two-step route.
constexpr std::size_t kMaxBodyBytes = 16u << 20;

/// Runs `f` for plateau `k`, its errors' pointers under /plateaus/k.
template <typename F>
auto ForPlateau(std::size_t k, F&& f) {
  const std::string at = "/plateaus/" + std::to_string(k);
  try {
    return f();
  } catch (const wire::ValidationError& e) {
    std::vector<wire::FieldError> errors = e.errors();
    for (wire::FieldError& fe : errors) {
      if (fe.parameter.empty()) fe.pointer = at + fe.pointer;
    }
    throw wire::ValidationError(std::move(errors), e.omitted());
  } catch (const HttpError&) {
    throw;
  } catch (const Error& e) {
    throw Error(e.kind(), "Plateau " + std::to_string(k) + ": " + e.what(), at + e.pointer());
  }
}

/// The body's plateaus, each parsed as a §3.1 calibration body, with the bytes to store.
struct Plateaus {
  std::vector<std::string> bodies;
  std::vector<wire::CalibrationRequest> requests;
};

Plateaus ParsePlateaus(const nlohmann::json& list) {
  Plateaus p;
  for (std::size_t k = 0; k < list.size(); ++k) {
    p.bodies.push_back(list[k].dump());
    p.requests.push_back(ForPlateau(k, [&] { return wire::ParseCalibrationJson(p.bodies[k]); }));
  }
  return p;
}

/// `run`: one §3.1 body across every plateau, split by its segments' temperatures
/// (SplitIntoPlateaus); each plateau is the run's request with that plateau's segments and
/// rows, stored as the §3.1 JSON of that request.
Plateaus SplitRun(const nlohmann::json& run, double min_separation_C) {
  const auto at = [](const std::string& why) {
    return wire::ValidationError({{"/run", why, "", false}}, 0);
  };
  wire::CalibrationRequest whole;
  try {
    whole = wire::ParseCalibrationJson(run.dump());
  } catch (const wire::ValidationError& e) {
    std::vector<wire::FieldError> errors = e.errors();
    for (wire::FieldError& fe : errors) {
      if (fe.parameter.empty()) fe.pointer = "/run" + fe.pointer;
    }
    throw wire::ValidationError(std::move(errors), e.omitted());
  }
  std::vector<SampleTable> tables;
  try {
    tables = SplitIntoPlateaus(whole.table, min_separation_C);
  } catch (const Error& e) {
    throw at(std::string("The run cannot be split into plateaus: ") + e.what() + ".");
  }
  Plateaus p;
  for (SampleTable& t : tables) {
    wire::CalibrationRequest one = whole;
    one.table = std::move(t);
    p.bodies.push_back(wire::RenderCalibrationJson(one));
    p.requests.push_back(std::move(one));
  }
  return p;
}

}  // namespace

void HandleSubmitThermalCalibrations(Call& call) {
  Services& s = call.services;
  const std::string serial = call.PathParam(0);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  if (MediaType(call.req) != "application/json") {
    throw HttpError(HttpFailure::kUnsupportedMediaType, "Content-Type must be application/json.");
  }
  const std::string text = ReadBody(call);
  if (text.size() > kMaxBodyBytes) {
    throw HttpError(HttpFailure::kPayloadTooLarge,
                    "A thermal-calibrations body is at most " +
                        std::to_string(kMaxBodyBytes >> 20) +
                        " MiB; post larger plateau runs one by one to /calibrations and name them "
                        "in POST /v1/sensors/" +
                        serial + "/thermal-models.");
  }
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  wire::ErrorCollector errors;
  if (doc.is_discarded() || !doc.is_object()) {
    errors.Malformed("",
                     "The body must be a JSON object {\"plateaus\": [<calibration body>, …], "
                     "\"t0_C\": 20}.");
    errors.ThrowIfAny();
  }
  RefuseUnknown(doc,
                {"plateaus", "run", "t0_C", "order", "sensor_class", "min_plateau_separation_C"},
                errors);
  const ThermalFitOptions options = ThermalOptionsOf(doc, errors);
  const bool one_run = doc.contains("run");
  const nlohmann::json* list = doc.contains("plateaus") ? &doc["plateaus"] : nullptr;
  if (one_run == (list != nullptr)) {
    errors.Malformed("/plateaus",
                     "The body holds either plateaus (an array of calibration bodies) or run "
                     "(one calibration body across every plateau), not both or neither.");
  } else if (one_run && !doc["run"].is_object()) {
    errors.Malformed("/run", "run must be one calibration body (docs/spec/api.md §3.1).");
  } else if (!one_run && (!list->is_array() || list->size() > kMaxPlateaus)) {
    errors.Malformed("/plateaus", "plateaus must be an array of at most " +
                                      std::to_string(kMaxPlateaus) + " calibration bodies.");
  }
  errors.ThrowIfAny();
  Plateaus plateaus =
      one_run ? SplitRun(doc["run"], options.min_plateau_separation_C) : ParsePlateaus(*list);
  const std::string where = one_run ? "/run" : "/plateaus";
  if (const std::size_t n = plateaus.requests.size(); n < kMinPlateaus || n > kMaxPlateaus) {
    errors.Unusable(where, "A thermal model needs at " +
                               (n < kMinPlateaus ? "least " + std::to_string(kMinPlateaus)
                                                 : "most " + std::to_string(kMaxPlateaus)) +
                               " plateaus; the body has " + std::to_string(n) + ".");
  }
  errors.ThrowIfAny();
  call.state.Step("parse");
  std::vector<std::string> ids;
  for (std::size_t k = 0; k < plateaus.bodies.size(); ++k) {
    SolvedSubmission solved = ForPlateau(
        k, [&] { return SolveSubmission(call, serial, std::move(plateaus.requests[k]), false); });
    solved.calibration.samples = {"application/json", "", std::move(plateaus.bodies[k])};
    const store::CalibrationRenderer render = RendererOf(solved);
    const store::AddCalibrationResult stored = TimedStore(s, "add_calibration", [&] {
      return s.store->AddCalibration(solved.calibration, render, std::nullopt);
    });
    RecordStored(call, solved, stored.calibration);
    ids.push_back(stored.calibration.id);
  }
  call.state.Step("store");
  FitAcross(call, serial, ids, options, false, where);
}

}  // namespace magcal::api::detail
