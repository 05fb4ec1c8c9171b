#pragma once
// A small, portable random source for the simulator. std::mt19937_64 is
// specified bit-exactly by the standard, but the std:: distributions are not,
// so uniform and normal variates are derived here to keep simulated data (and
// the figures in docs/paper-reproduction.md) identical across libraries.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace magcal::sim {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Standard normal (Box–Muller; the second variate is kept for the next call).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = Uniform();
    while (u1 <= 0.0) u1 = Uniform();
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double t = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(t);
    has_spare_ = true;
    return r * std::cos(t);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace magcal::sim
