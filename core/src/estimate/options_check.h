#pragma once
// Option checks shared by the robust and the ellipsoid fits (private to core/src/estimate).

#include <cmath>
#include <string>

namespace magcal::detail {

/// False with a sentence in `*why` (if given) when `ok` is false; else true.
inline bool Require(bool ok, const char* sentence, std::string* why) {
  if (!ok && why != nullptr) *why = sentence;
  return ok;
}

/// Both fits use a loss on σ-normalised residuals and reject samples beyond a
/// threshold: the scale must be positive, the threshold above one σ.
inline bool LossAndOutlierValid(double loss_scale, double outlier_threshold, std::string* why) {
  return Require(loss_scale > 0.0 && std::isfinite(loss_scale), "loss_scale must be > 0", why) &&
         Require(outlier_threshold > 1.0 && std::isfinite(outlier_threshold),
                 "outlier_threshold must be > 1 noise sigma", why);
}

}  // namespace magcal::detail
