#include "magcal/client/compensator.h"

#include <cmath>

#include "magcal/calib/metrics.h"
#include "magcal/client/errors.h"
#include "magcal/common/angles.h"

namespace magcal::client {
namespace {

SensorModel CheckedModel(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset) {
  if (!matrix.allFinite() || !offset.allFinite()) {
    throw ClientError(FailureKind::kBadInput,
                      "the parameter set holds a non-finite matrix or offset entry");
  }
  return SensorModel{matrix, offset};
}

}  // namespace

ReferenceField SiteField(double north_nT, double east_nT, double down_nT, YawZero yaw_zero) {
  if (yaw_zero == YawZero::kMagneticNorth) {
    return ReferenceField::FromNed(std::hypot(north_nT, east_nT), 0.0, down_nT);
  }
  return ReferenceField::FromNed(north_nT, east_nT, down_nT);
}

ReferenceField SiteField(const wire::FieldAnswer& answer, YawZero yaw_zero) {
  return SiteField(answer.north_nT, answer.east_nT, answer.down_nT, yaw_zero);
}

Compensator::Compensator(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset)
    : model_(CheckedModel(matrix, offset)), compensator_(model_) {
  // A matrix this close to singular would turn sensor noise into arbitrary fields.
  if (!(compensator_.ReciprocalCondition() > 1e-12)) {
    throw ClientError(FailureKind::kBadInput,
                      "the parameter matrix is singular (reciprocal condition " +
                          std::to_string(compensator_.ReciprocalCondition()) +
                          "); it cannot compensate anything");
  }
}

Compensator::Compensator(const wire::ParameterSet& set) : Compensator(set.matrix, set.offset) {}

double Compensator::RollDeg(const Eigen::Vector3d& b_body_nT, double yaw_deg, double pitch_deg,
                            const ReferenceField& site) {
  return RadToDeg(
      calib::RollFromCompensated(b_body_nT, DegToRad(yaw_deg), DegToRad(pitch_deg), site));
}

}  // namespace magcal::client
