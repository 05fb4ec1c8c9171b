#pragma once
// Applying a parameter set on a production station (docs/spec/model.md §6(e), §9):
//
//   B_body = matrix⁻¹ (V − offset)        (nT, body frame; QR solve, no explicit inverse)
//   γ̂ = atan2(BZ0·B̂y − BY0·B̂z, BY0·B̂y + BZ0·B̂z)   (roll, given yaw, pitch, site field)
//
// The compensation itself is magcal::Compensator and the roll is
// magcal::calib::RollFromCompensated of the core, so a station computes
// exactly what the service computed when it reported its figures.

#include <Eigen/Core>
#include <string>

#include "magcal/model/frames.h"
#include "magcal/model/sensor_model.h"
#include "magcal/model/site.h"
#include "magcal/wire/resources.h"

namespace magcal::client {

/// Turntable / carrier yaw origin (docs/spec/api.md turntable.yaw_zero): the core type.
using magcal::YawZero;

/// The site field in NSE (docs/spec/model.md §1.2) from the NED components of a field
/// answer; with kMagneticNorth the horizontal component is turned onto north
/// (b = (H, −Z, 0)), as the service does for magnetic_north.
ReferenceField SiteField(double north_nT, double east_nT, double down_nT, YawZero yaw_zero);
ReferenceField SiteField(const wire::FieldAnswer& answer, YawZero yaw_zero);

class Compensator {
 public:
  /// From the model V = matrix · B + offset (output units per nT, output units).
  /// Throws ClientError(kBadInput) when the matrix is singular or not finite.
  Compensator(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset);
  /// From a (verified) parameter answer.
  explicit Compensator(const wire::ParameterSet& set);

  /// B_body (nT) = matrix⁻¹ (v − offset), v in the set's output unit.
  [[nodiscard]] Eigen::Vector3d FieldBody_nT(const Eigen::Vector3d& v) const {
    return compensator_.Apply(v);
  }

  /// Roll (degrees, in (−180, 180]) of a compensated body field `b_body_nT`
  /// at yaw and pitch (degrees, turntable convention of docs/spec/model.md §2.1) in the
  /// site field `site` (NSE, nT). Ill-conditioned when the nose points along
  /// the field.
  [[nodiscard]] static double RollDeg(const Eigen::Vector3d& b_body_nT, double yaw_deg,
                                      double pitch_deg, const ReferenceField& site);

  [[nodiscard]] const SensorModel& model() const { return model_; }

 private:
  SensorModel model_;
  magcal::Compensator compensator_;
};

}  // namespace magcal::client
