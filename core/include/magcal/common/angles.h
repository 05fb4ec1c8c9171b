#pragma once
// Angles cross module boundaries in degrees and are radians inside the
// mathematics. These two functions are the one place the conversion happens.

#include <cmath>
#include <numbers>

namespace magcal {

/// Degrees to radians. Templated so that Ceres Jets flow through.
template <typename T>
constexpr T DegToRad(const T& deg) {
  return deg * T(std::numbers::pi / 180.0);
}

/// Radians to degrees.
template <typename T>
constexpr T RadToDeg(const T& rad) {
  return rad * T(180.0 / std::numbers::pi);
}

/// Wraps an angle in radians to (-pi, pi].
inline double WrapPi(double rad) {
  double w = std::remainder(rad, 2.0 * std::numbers::pi);
  if (w <= -std::numbers::pi) w += 2.0 * std::numbers::pi;
  return w;
}

}  // namespace magcal
