#include "magcal/model/sensor_model.h"

#include <Eigen/SVD>

namespace magcal {

StagedParameters StagedParameters::FromModel(const SensorModel& model) {
  StagedParameters p;
  p.gain = model.matrix.rowwise().norm();
  for (int i = 0; i < 3; ++i) p.unit_rows.row(i) = model.matrix.row(i) / p.gain(i);
  p.offset = model.offset;
  return p;
}

SensorModel StagedParameters::ToModel() const { return {gain.asDiagonal() * unit_rows, offset}; }

Compensator::Compensator(const SensorModel& model) : qr_(model.matrix), offset_(model.offset) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(model.matrix);
  const auto& s = svd.singularValues();
  rcond_ = s(0) > 0.0 ? s(2) / s(0) : 0.0;
}

}  // namespace magcal
