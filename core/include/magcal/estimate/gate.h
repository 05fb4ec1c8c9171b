#pragma once
// One quality gate of a verdict: the type the estimators fill, the wire schema
// renders and parses, and the clients print (header only, no Ceres).

#include <string>

namespace magcal {

/// One quality gate: a named check, its value, its limit and (when it fails,
/// and also when it passes) a sentence an operator can act on.
struct Gate {
  std::string name;  ///< residual_rms, conditioning, parameter_std, coverage, ...
  bool passed = true;
  double value = 0.0;
  double limit = 0.0;
  std::string reason;  ///< what the value means and, if failed, what to do
  /// false: the value is reported, not held against the limit (nothing to judge
  /// it by, e.g. offsets without a declared zero-field output); `passed` is then
  /// true so that it never rejects a calibration.
  bool judged = true;

  friend bool operator==(const Gate&, const Gate&) = default;
};

}  // namespace magcal
