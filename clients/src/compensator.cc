#include "magcal/client/compensator.h"

#include <cmath>

#include "magcal/calib/metrics.h"
#include "magcal/client/errors.h"
#include "magcal/common/angles.h"
#include "magcal/common/error.h"

namespace magcal::client {
namespace {

SensorModel CheckedModel(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset) {
  if (!matrix.allFinite() || !offset.allFinite()) {
    throw ClientError(FailureKind::kBadInput,
                      "the parameter set holds a non-finite matrix or offset entry");
  }
  return SensorModel{matrix, offset};
}

/// The core's model of a wire block (its shape was checked when the set was parsed).
calib::ThermalModel ModelOf(const wire::ThermalBlock& b) {
  calib::ThermalModel m;
  m.t0_C = b.t0_C;
  m.min_C = b.min_C;
  m.max_C = b.max_C;
  m.order = b.order;
  const auto width = static_cast<Eigen::Index>(b.order + 1);
  m.coefficients.resize(12, width);
  m.std.resize(12, width);
  if (b.coefficients.size() != 12 || b.std.size() != 12) {
    throw ClientError(FailureKind::kBadInput, "the temperature block does not hold 12 rows");
  }
  for (std::size_t i = 0; i < 12; ++i) {
    if (b.coefficients[i].size() != static_cast<std::size_t>(width) ||
        b.std[i].size() != static_cast<std::size_t>(width)) {
      throw ClientError(FailureKind::kBadInput, "row " + std::to_string(i) +
                                                    " of the temperature block does not hold " +
                                                    std::to_string(width) + " coefficients");
    }
    for (Eigen::Index k = 0; k < width; ++k) {
      m.coefficients(static_cast<Eigen::Index>(i), k) =
          b.coefficients[i][static_cast<std::size_t>(k)];
      m.std(static_cast<Eigen::Index>(i), k) = b.std[i][static_cast<std::size_t>(k)];
    }
  }
  if (!m.coefficients.allFinite()) {
    throw ClientError(FailureKind::kBadInput, "the temperature block holds a non-finite entry");
  }
  return m;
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

Compensator::Compensator(const wire::ParameterSet& set) : Compensator(set.matrix, set.offset) {
  if (set.temperature) thermal_ = ModelOf(*set.temperature);
}

void Compensator::RefuseWithoutTemperature() {
  throw ClientError(FailureKind::kBadInput,
                    "the parameter set is a thermal one (it has a temperature block): it is "
                    "applied at the sensor's temperature, so give one (magcal apply "
                    "--temperature-column NAME)");
}

Compensator::Applied Compensator::Apply(const Eigen::Vector3d& v, double temperature_C,
                                        calib::OutsideRange outside) const {
  Applied out;
  out.evaluated_at_C = temperature_C;
  if (!thermal_) {
    out.field_nT = compensator_.Apply(v);
    return out;
  }
  calib::ThermalEvaluation at;
  try {
    at = calib::EvaluateThermal(*thermal_, temperature_C, outside);
  } catch (const Error& e) {
    throw ClientError(FailureKind::kBadInput, e.what());
  }
  const magcal::Compensator here(at.model);
  out.field_nT = here.Apply(v);
  out.evaluated_at_C = at.evaluated_at_C;
  out.clamped = at.clamped;
  out.warning = std::move(at.warning);
  return out;
}

double Compensator::RollDeg(const Eigen::Vector3d& b_body_nT, double yaw_deg, double pitch_deg,
                            const ReferenceField& site) {
  return RadToDeg(
      calib::RollFromCompensated(b_body_nT, DegToRad(yaw_deg), DegToRad(pitch_deg), site));
}

}  // namespace magcal::client
