#pragma once
// The figures resource of a calibration (figures.cc), served and cached by
// figures_handler.cc.

#include <nlohmann/json.hpp>

#include "magcal/common/samples.h"
#include "magcal/store/records.h"
#include "magcal/store/store.h"

namespace magcal::api::detail {

/// The sample table of a calibration from its stored raw samples (JSON or CSV body).
SampleTable TableOf(const store::CalibrationRecord& record, const store::RawSamples& raw);

/// The figures resource of one calibration from its record and its sample table.
nlohmann::json ComputeFigures(const store::CalibrationRecord& record, const SampleTable& table);

}  // namespace magcal::api::detail
