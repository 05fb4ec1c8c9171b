#pragma once
// How much of the unit sphere a set of field directions covers: the sphere is
// cut into 10 bands of equal height in z (hence equal area, Archimedes) and
// each band into 10 sectors of longitude, giving 100 cells of equal area;
// the coverage is the fraction of cells holding at least one direction.
// A full calibration protocol turns the field through most cells; a few
// static attitudes or a sensor turned about one axis cover a small part.

#include <Eigen/Core>
#include <span>

namespace magcal {

inline constexpr int kCoverageCells = 100;

/// The cell (0..99) of a non-zero vector; its length does not matter.
int CoverageCell(const Eigen::Vector3d& direction);

/// Fraction (0..1) of the 100 equal-area cells hit by the directions
/// (zero vectors are ignored).
double SphereCoverage(std::span<const Eigen::Vector3d> directions);

}  // namespace magcal
