#pragma once
// Applying a parameter set on a production station (docs/spec/model.md §6(e), §9):
//
//   B_body = matrix⁻¹ (V − offset)        (nT, body frame; QR solve, no explicit inverse)
//   γ̂ = atan2(BZ0·B̂y − BY0·B̂z, BY0·B̂y + BZ0·B̂z)   (roll, given yaw, pitch, site field)
//
// The compensation itself is magcal::Compensator and the roll is
// magcal::calib::RollFromCompensated of the core, so a station computes
// exactly what the service computed when it reported its figures.
//
// A thermal set (its `temperature` block, docs/spec/api.md §4.3, model.md §18) is applied
// at a temperature: Apply(v, temperature_C) evaluates M(T) and c(T) with
// magcal::calib::EvaluateThermal; outside the calibrated range it refuses, or clamps to
// the nearest edge with a warning when asked. FieldBody_nT (no temperature) refuses a
// thermal set. A set without the block is applied as before, whatever the temperature.

#include <Eigen/Core>
#include <optional>
#include <string>

#include "magcal/calib/thermal_model.h"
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

  /// B_body (nT) = matrix⁻¹ (v − offset), v in the set's output unit. Throws
  /// ClientError(kBadInput) for a thermal set: it needs a temperature (Apply).
  [[nodiscard]] Eigen::Vector3d FieldBody_nT(const Eigen::Vector3d& v) const {
    if (thermal_) RefuseWithoutTemperature();
    return compensator_.Apply(v);
  }

  /// What Apply computed: the field and, when the temperature was clamped, why.
  struct Applied {
    Eigen::Vector3d field_nT = Eigen::Vector3d::Zero();
    double evaluated_at_C = 0.0;  ///< the temperature whose parameters were used
    bool clamped = false;
    std::string warning;  ///< when clamped: what was asked and what was used
  };
  /// B_body (nT) at `temperature_C` (°C): a thermal set's M(T), c(T); a set without a
  /// temperature block ignores it (exactly FieldBody_nT). Outside a thermal set's range:
  /// ClientError(kBadInput) naming the temperature and the range under kRefuse, else the
  /// edge's parameters with a warning. A non-finite temperature is refused either way.
  [[nodiscard]] Applied Apply(const Eigen::Vector3d& v, double temperature_C,
                              calib::OutsideRange outside = calib::OutsideRange::kRefuse) const;

  /// True when the set carries a temperature block.
  [[nodiscard]] bool thermal() const { return thermal_.has_value(); }
  [[nodiscard]] const std::optional<calib::ThermalModel>& thermal_model() const { return thermal_; }

  /// Roll (degrees, in (−180, 180]) of a compensated body field `b_body_nT`
  /// at yaw and pitch (degrees, turntable convention of docs/spec/model.md §2.1) in the
  /// site field `site` (NSE, nT). Ill-conditioned when the nose points along
  /// the field.
  [[nodiscard]] static double RollDeg(const Eigen::Vector3d& b_body_nT, double yaw_deg,
                                      double pitch_deg, const ReferenceField& site);

  [[nodiscard]] const SensorModel& model() const { return model_; }

 private:
  [[noreturn]] static void RefuseWithoutTemperature();

  SensorModel model_;
  magcal::Compensator compensator_;
  std::optional<calib::ThermalModel> thermal_;
};

}  // namespace magcal::client
