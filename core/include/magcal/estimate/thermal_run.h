#pragma once
// One run across a chamber's plateaus, split into one table per plateau (docs/spec/model.md
// §18.6b, docs/spec/api.md §10 "One POST with every plateau"): a station that records every
// plateau in one acquisition posts it as one body whose rows carry `temperature_C`; each
// segment belongs to the plateau of its median temperature.

#include <vector>

#include "magcal/common/samples.h"

namespace magcal {

/// The plateaus of `run`, coldest first: its segments sorted by their rows' median
/// temperature, a new plateau wherever the step to the next segment's median is half of
/// `min_separation_C` or more (a plateau's own segments differ by the thermometer's noise and
/// the soak's tail, far less; plateaus closer than `min_separation_C` are refused by the fit
/// anyway). Each table keeps its segments (ids, kinds, roles) and their rows in the run's
/// order, with their temperatures. Throws magcal::Error (kUnprocessable) when the run has no
/// temperature column, or a segment no rows.
std::vector<SampleTable> SplitIntoPlateaus(const SampleTable& run, double min_separation_C);

}  // namespace magcal
