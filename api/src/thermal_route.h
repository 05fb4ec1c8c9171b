#pragma once
// What the two thermal routes share (docs/spec/api.md §10): POST
// /v1/sensors/{serial}/thermal-models (stored plateau calibrations named by id) and POST
// /v1/sensors/{serial}/thermal-calibrations (the plateaus' samples in one body, each stored
// as a calibration first). Both end in FitAcross, so both give the same thermal model.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "call.h"
#include "magcal/estimate/thermal_fit.h"
#include "magcal/wire/validation.h"

namespace magcal::api::detail {

/// The options of a thermal body (t0_C required; order, sensor_class,
/// min_plateau_separation_C), each bad member reported at its pointer.
ThermalFitOptions ThermalOptionsOf(const nlohmann::json& doc, wire::ErrorCollector& errors);

/// Fits the thermal model of `serial` across its stored calibrations `ids` (each unusable
/// one reported at `at`/k) and answers: 201 with the stored thermal parameter set when the
/// model passes and this is no dry run, else 200 with the model and its verdict.
void FitAcross(Call& call, const std::string& serial, const std::vector<std::string>& ids,
               const ThermalFitOptions& options, bool dry_run, const std::string& at);

}  // namespace magcal::api::detail
