#pragma once
// The parts of a calibration submission (docs/spec/api.md §3) that every route storing
// calibrations shares: POST /v1/sensors/{serial}/calibrations and, one per plateau,
// POST /v1/sensors/{serial}/thermal-calibrations (§10).

#include <string>

#include "call.h"
#include "magcal/service/calibration_workflow.h"
#include "magcal/store/store.h"
#include "magcal/wire/calibration_request.h"
#include "station_submit.h"

namespace magcal::api::detail {

/// A parsed submission solved and judged, ready to store.
struct SolvedSubmission {
  service::CalibrationRun run;
  store::NewCalibration calibration;  ///< all but its samples
  StationVerdict station;
  std::string unit;
};

/// Solves `request` for `serial` (errors of the site and reference named as query
/// parameters when `from_query`) and judges its station (docs/spec/model.md §16.3).
SolvedSubmission SolveSubmission(Call& call, const std::string& serial,
                                 wire::CalibrationRequest request, bool from_query);

/// The renderer AddCalibration calls for it: the calibration resource and its digest.
store::CalibrationRenderer RendererOf(const SolvedSubmission& solved);

/// After the store: the station's status, the metrics and the figures cache.
void RecordStored(Call& call, SolvedSubmission& solved, const store::CalibrationRecord& stored);

}  // namespace magcal::api::detail
