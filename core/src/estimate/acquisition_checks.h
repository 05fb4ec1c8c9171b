#pragma once
// Checks of the raw outputs before and beside a fit (private to core/src/estimate, used by
// calibrate.cc): flat extremes (the clipping gate), outputs that do not respond (the
// channels gate, docs/spec/model.md §9.4) and sweeps that do not sweep (docs/spec/api.md §3.1).

#include <vector>

#include "magcal/estimate/calibrate.h"
#include "magcal/estimate/quality_gates.h"

namespace magcal::detail {

/// A clipped output repeats its rail value: per axis and end, the samples within 0.001 σ
/// of the extreme (one sample for noisy, unclipped data), the most of them in `gi`.
void FindFlatExtremes(const SampleTable& table, double noise_estimate, GateInputs& gi);

/// Each output's distinct levels over the fit and held-out rows, into `gi`. Throws
/// magcal::Error (kUnprocessable) naming a dead output when `method` is the ellipsoid:
/// without attitudes its samples lie on a plane, which fixes no ellipsoid.
void CheckChannels(const CalibrationInput& in, const std::vector<std::size_t>& fit_rows,
                   const std::vector<std::size_t>& validate_rows, Method method, GateInputs& gi);

/// A sweep segment turns its swept angle (api.md §3.1: one setting of the fixed angles and
/// full turns of the swept one). Throws magcal::Error (kUnprocessable) naming the first
/// segment whose swept angle stays within kSweepThatDoesNotTurnDeg: the angle columns swapped
/// when another of its angles turns through kSweepThatTurnsDeg or more, else an encoder that
/// reads nothing or a static segment declared as a sweep. A table without attitudes passes.
inline constexpr double kSweepThatDoesNotTurnDeg = 5.0;
inline constexpr double kSweepThatTurnsDeg = 90.0;
void CheckSweepsTurn(const SampleTable& table);

}  // namespace magcal::detail
