#pragma once
// Frames and turntable attitude (docs/spec/model.md §1–§2).
//
// Navigation frame NSE: x = geographic North, y = up ("Sky"), z = East.
// Body frame XYZ: X = nose (roll axis), Y = up and Z = right at zero attitude.
// Turntable order: yaw β about Y, then pitch α about the new Z, then roll γ
// about the new X; all right-handed and passive (coordinates of a fixed
// vector in the rotated frame). Everything here takes radians and is
// templated on the scalar so that Ceres Jets flow through.

#include <Eigen/Core>
#include <cmath>

namespace magcal {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

/// Passive rotation about Y by β (docs/spec/model.md §2.1 Ry).
template <typename T>
Mat3<T> RotY(const T& beta) {
  using std::cos;
  using std::sin;
  const T c = cos(beta), s = sin(beta);
  Mat3<T> r;
  r << c, T(0), -s, T(0), T(1), T(0), s, T(0), c;
  return r;
}

/// Passive rotation about Z by α (docs/spec/model.md §2.1 Rz).
template <typename T>
Mat3<T> RotZ(const T& alpha) {
  using std::cos;
  using std::sin;
  const T c = cos(alpha), s = sin(alpha);
  Mat3<T> r;
  r << c, s, T(0), -s, c, T(0), T(0), T(0), T(1);
  return r;
}

/// Passive rotation about X by γ (docs/spec/model.md §2.1 Rx).
template <typename T>
Mat3<T> RotX(const T& gamma) {
  using std::cos;
  using std::sin;
  const T c = cos(gamma), s = sin(gamma);
  Mat3<T> r;
  r << T(1), T(0), T(0), T(0), c, s, T(0), -s, c;
  return r;
}

/// C(β,α,γ) = Rx(γ)·Rz(α)·Ry(β): NSE navigation coordinates -> body coordinates.
/// Rows are the body axes in navigation coordinates (row 0 is the nose).
template <typename T>
Mat3<T> NavToBody(const T& yaw_rad, const T& pitch_rad, const T& roll_rad) {
  return RotX(roll_rad) * RotZ(pitch_rad) * RotY(yaw_rad);
}

/// T = [[1,0,0],[0,0,-1],[0,1,0]]: NED -> NSE, and also FRD -> body XYZ
/// (docs/spec/model.md §1.2 and §1.4). B_N = X, B_S = -Z, B_E = Y.
template <typename T>
Vec3<T> NedToNse(const Vec3<T>& ned) {
  return Vec3<T>(ned(0), -ned(2), ned(1));
}

/// Inverse of NedToNse.
template <typename T>
Vec3<T> NseToNed(const Vec3<T>& nse) {
  return Vec3<T>(nse(0), nse(2), -nse(1));
}

/// The field vector in NSE from total intensity F (nT), inclination I
/// (radians, positive down) and declination D (radians, positive east):
/// X = F cos I cos D, Y = F cos I sin D, Z = F sin I (docs/spec/model.md §1.2).
template <typename T>
Vec3<T> FieldNseFromFid(const T& total_nT, const T& incl_rad, const T& decl_rad) {
  using std::cos;
  using std::sin;
  const Vec3<T> ned(total_nT * cos(incl_rad) * cos(decl_rad),
                    total_nT * cos(incl_rad) * sin(decl_rad), total_nT * sin(incl_rad));
  return NedToNse(ned);
}

/// A reference field at the site, in NSE coordinates (nT).
struct ReferenceField {
  Eigen::Vector3d nse_nT = Eigen::Vector3d::Zero();

  /// From the NED components a geomagnetic model gives (nT).
  static ReferenceField FromNed(double north_nT, double east_nT, double down_nT) {
    return {NedToNse<double>(Eigen::Vector3d(north_nT, east_nT, down_nT))};
  }
  /// From total intensity (nT), inclination and declination (degrees).
  static ReferenceField FromFid(double total_nT, double inclination_deg, double declination_deg);

  [[nodiscard]] double total_nT() const { return nse_nT.norm(); }
  [[nodiscard]] double horizontal_nT() const { return std::hypot(nse_nT(0), nse_nT(2)); }
  /// Inclination, degrees, positive down.
  [[nodiscard]] double inclination_deg() const;
  /// Declination, degrees, positive east.
  [[nodiscard]] double declination_deg() const;
};

/// The zero-roll body components of docs/spec/model.md §2.2 for yaw β and pitch α
/// (radians): Bx0 (independent of roll), BY0 and BZ0 (By, Bz at γ = 0).
struct ZeroRollField {
  double bx0_nT;
  double by0_nT;
  double bz0_nT;
};
ZeroRollField ZeroRollComponents(const Eigen::Vector3d& b_nse_nT, double yaw_rad, double pitch_rad);

/// The swept axis of a sweep (docs/spec/model.md §2.3), in body coordinates; it does
/// not depend on the swept angle. Roll: e_x; yaw: (sα, cα cγ, −cα sγ);
/// pitch: (0, sγ, cγ).
enum class SweepAxis { kRoll, kYaw, kPitch };
Eigen::Vector3d SweepAxisBody(SweepAxis axis, double yaw_rad, double pitch_rad, double roll_rad);
/// The same axis in navigation (NSE) coordinates. Roll: the nose x_n(β,α);
/// yaw: (0,1,0); pitch: (sβ, 0, cβ).
Eigen::Vector3d SweepAxisNav(SweepAxis axis, double yaw_rad, double pitch_rad, double roll_rad);

}  // namespace magcal
