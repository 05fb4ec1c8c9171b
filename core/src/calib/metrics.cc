#include "magcal/calib/metrics.h"

#include <cmath>
#include <unordered_map>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"

namespace magcal::calib {

double RollFromCompensated(const Eigen::Vector3d& b_body_nT, double yaw_rad, double pitch_rad,
                           const ReferenceField& reference) {
  const ZeroRollField z = ZeroRollComponents(reference.nse_nT, yaw_rad, pitch_rad);
  const double by = b_body_nT(1), bz = b_body_nT(2);
  return std::atan2(z.bz0_nT * by - z.by0_nT * bz, z.by0_nT * by + z.bz0_nT * bz);
}

ErrorStats ErrorAccumulator::Stats() const {
  ErrorStats s;
  s.count = count_;
  s.max = max_abs_;
  s.rms = count_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(count_)) : 0.0;
  return s;
}

Evaluation Evaluate(const SampleTable& table, const SensorModel& model,
                    const ReferenceField& reference, const EvaluationSelection& selection) {
  if (!table.attitudes_known) {
    throw Error(ErrorKind::kUnprocessable,
                "Field and roll errors need the turntable angles, and this sample table has none.");
  }
  if (!model.matrix.allFinite() || !model.offset.allFinite()) {
    throw Error(ErrorKind::kUnprocessable, "The model to evaluate contains non-finite numbers.");
  }
  const Compensator compensator(model);
  if (!(compensator.ReciprocalCondition() > 1e-12)) {
    throw Error(ErrorKind::kUnprocessable,
                "The model matrix is singular, so the field cannot be compensated.");
  }
  std::unordered_map<int, const Segment*> segments;
  for (const Segment& s : table.segments) segments.emplace(s.id, &s);

  const double total = reference.total_nT();
  ErrorAccumulator field, roll;
  for (const Sample& row : table.rows) {
    const auto it = segments.find(row.segment);
    if (it == segments.end()) continue;
    const Segment& seg = *it->second;
    if (seg.role != selection.role) continue;
    if (selection.kind.has_value() && seg.kind != *selection.kind) continue;
    const Eigen::Vector3d b = compensator.Apply(row.v);
    field.Add(b.norm() - total);
    const double gamma =
        RollFromCompensated(b, DegToRad(row.yaw_deg), DegToRad(row.pitch_deg), reference);
    roll.Add(RadToDeg(WrapPi(gamma - DegToRad(row.roll_deg))));
  }
  if (field.Stats().count == 0) {
    throw Error(ErrorKind::kUnprocessable,
                std::string("No sample belongs to the evaluation set (role '") +
                    std::string(ToString(selection.role)) + "'" +
                    (selection.kind ? ", kind '" + std::string(ToString(*selection.kind)) + "'"
                                    : std::string()) +
                    ").");
  }
  return {field.Stats(), roll.Stats()};
}

SensorModel NominalConversion(const Eigen::Vector3d& nominal_gain_V_per_nT, double zero_V) {
  return {nominal_gain_V_per_nT.asDiagonal(), Eigen::Vector3d::Constant(zero_V)};
}

SensorModel PerAxisConversion(const SensorModel& estimated) {
  return {estimated.matrix.rowwise().norm().asDiagonal(), estimated.offset};
}

}  // namespace magcal::calib
