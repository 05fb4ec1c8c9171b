#include "magcal/estimate/coverage.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace magcal {
namespace {
constexpr int kBands = 10;
constexpr int kSectors = kCoverageCells / kBands;
}  // namespace

int CoverageCell(const Eigen::Vector3d& direction) {
  const Eigen::Vector3d u = direction.normalized();
  const int band =
      std::clamp(static_cast<int>(std::floor((u(2) + 1.0) * 0.5 * kBands)), 0, kBands - 1);
  const double lon = std::atan2(u(1), u(0)) + std::numbers::pi;  // [0, 2π]
  const int sector = std::clamp(
      static_cast<int>(std::floor(lon / (2.0 * std::numbers::pi) * kSectors)), 0, kSectors - 1);
  return band * kSectors + sector;
}

double SphereCoverage(std::span<const Eigen::Vector3d> directions) {
  std::array<bool, kCoverageCells> hit{};
  for (const Eigen::Vector3d& d : directions) {
    if (!(d.squaredNorm() > 0.0) || !d.allFinite()) continue;
    hit[static_cast<std::size_t>(CoverageCell(d))] = true;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), true)) / kCoverageCells;
}

}  // namespace magcal
