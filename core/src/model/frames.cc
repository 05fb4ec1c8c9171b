#include "magcal/model/frames.h"

#include "magcal/common/angles.h"

namespace magcal {

ReferenceField ReferenceField::FromFid(double total_nT, double inclination_deg,
                                       double declination_deg) {
  return {FieldNseFromFid<double>(total_nT, DegToRad(inclination_deg), DegToRad(declination_deg))};
}

double ReferenceField::inclination_deg() const {
  // Z (down) = -B_S.
  return RadToDeg(std::atan2(-nse_nT(1), horizontal_nT()));
}

double ReferenceField::declination_deg() const {
  return RadToDeg(std::atan2(nse_nT(2), nse_nT(0)));
}

ZeroRollField ZeroRollComponents(const Eigen::Vector3d& b, double yaw_rad, double pitch_rad) {
  const double ca = std::cos(pitch_rad), sa = std::sin(pitch_rad);
  const double cb = std::cos(yaw_rad), sb = std::sin(yaw_rad);
  return {ca * cb * b(0) + sa * b(1) - ca * sb * b(2), -sa * cb * b(0) + ca * b(1) + sa * sb * b(2),
          sb * b(0) + cb * b(2)};
}

Eigen::Vector3d SweepAxisBody(SweepAxis axis, double /*yaw_rad*/, double pitch_rad,
                              double roll_rad) {
  switch (axis) {
    case SweepAxis::kRoll:
      return Eigen::Vector3d::UnitX();
    case SweepAxis::kYaw:
      return {std::sin(pitch_rad), std::cos(pitch_rad) * std::cos(roll_rad),
              -std::cos(pitch_rad) * std::sin(roll_rad)};
    case SweepAxis::kPitch:
      return {0.0, std::sin(roll_rad), std::cos(roll_rad)};
  }
  return Eigen::Vector3d::UnitX();
}

Eigen::Vector3d SweepAxisNav(SweepAxis axis, double yaw_rad, double pitch_rad,
                             double /*roll_rad*/) {
  switch (axis) {
    case SweepAxis::kRoll:
      return {std::cos(pitch_rad) * std::cos(yaw_rad), std::sin(pitch_rad),
              -std::cos(pitch_rad) * std::sin(yaw_rad)};
    case SweepAxis::kYaw:
      return Eigen::Vector3d::UnitY();
    case SweepAxis::kPitch:
      return {std::sin(yaw_rad), 0.0, std::cos(yaw_rad)};
  }
  return Eigen::Vector3d::UnitY();
}

}  // namespace magcal
