#include "magcal/estimate/identifiability.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/SVD>
#include <cmath>
#include <vector>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"

namespace magcal {
namespace {

constexpr int kAll = 21;  // m 9, c 3, (F/F_ref, I, D) 3, ω 3, β0, α0, γ0

struct FullResidual {
  double yaw, pitch, roll;  // radians
  Eigen::Vector3d v;
  double f_ref;

  template <typename T>
  bool operator()(const T* p, T* r) const {
    const Vec3<T> b = FieldNseFromFid(p[12] * T(f_ref), p[13], p[14]);
    const Vec3<T> body = NavToBody(T(yaw) + p[18], T(pitch) + p[19], T(roll) + p[20]) * b;
    T x[3] = {body(0), body(1), body(2)}, y[3];
    ceres::AngleAxisRotatePoint(p + 15, x, y);  // R_m · B_body
    for (int i = 0; i < 3; ++i) {
      r[i] = T(v(i)) - (p[3 * i] * y[0] + p[3 * i + 1] * y[1] + p[3 * i + 2] * y[2]) - p[9 + i];
    }
    return true;
  }
};

std::vector<int> Columns(ExtraParameter extra) {
  std::vector<int> c = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 14};
  switch (extra) {
    case ExtraParameter::kNone:
      break;
    case ExtraParameter::kTotalField:
      c.push_back(12);
      break;
    case ExtraParameter::kMountingRotation:
      c.insert(c.end(), {15, 16, 17});
      break;
    case ExtraParameter::kYawZero:
      c.push_back(18);
      break;
    case ExtraParameter::kPitchZero:
      c.push_back(19);
      break;
    case ExtraParameter::kRollZero:
      c.push_back(20);
      break;
  }
  return c;
}

}  // namespace

std::string_view ToString(ExtraParameter p) {
  switch (p) {
    case ExtraParameter::kNone:
      return "M, c, I, D (F fixed)";
    case ExtraParameter::kTotalField:
      return "+ F";
    case ExtraParameter::kMountingRotation:
      return "+ mounting rotation R_m";
    case ExtraParameter::kYawZero:
      return "+ yaw zero";
    case ExtraParameter::kRollZero:
      return "+ roll zero";
    case ExtraParameter::kPitchZero:
      return "+ pitch zero";
  }
  return "";
}

Identifiability AnalyseIdentifiability(const SampleTable& table, std::span<const std::size_t> rows,
                                       const ReferenceField& reference, const SensorModel& model,
                                       ExtraParameter extra) {
  if (!table.attitudes_known || rows.empty()) {
    throw Error(ErrorKind::kUnprocessable, "identifiability needs samples with known attitudes");
  }
  const double f = reference.total_nT();
  const Eigen::Vector3d ned = NseToNed<double>(reference.nse_nT);
  double p[kAll] = {};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) p[3 * i + j] = model.matrix(i, j);
    p[9 + i] = model.offset(i);
  }
  p[12] = 1.0;
  p[13] = std::atan2(ned(2), std::hypot(ned(0), ned(1)));
  p[14] = std::atan2(ned(1), ned(0));
  const std::vector<int> cols = Columns(extra);
  Eigen::MatrixXd j(3 * static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(cols.size()));
  const double* params[] = {p};
  Eigen::Matrix<double, 3, kAll, Eigen::RowMajor> jac;
  double* jacs[] = {jac.data()};
  double r[3];
  Eigen::Index row = 0;
  for (const std::size_t i : rows) {
    const Sample& s = table.rows[i];
    const ceres::AutoDiffCostFunction<FullResidual, 3, kAll> cost(
        new FullResidual{DegToRad(s.yaw_deg), DegToRad(s.pitch_deg), DegToRad(s.roll_deg), s.v, f});
    cost.Evaluate(params, r, jacs);
    for (std::size_t k = 0; k < cols.size(); ++k) {
      j.block<3, 1>(row, static_cast<Eigen::Index>(k)) = jac.col(cols[k]);
    }
    row += 3;
  }
  for (Eigen::Index k = 0; k < j.cols(); ++k) {
    const double n = j.col(k).norm();
    if (n > 0.0) j.col(k) /= n;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j);
  Identifiability out;
  out.parameters = static_cast<int>(cols.size());
  out.singular_values = svd.singularValues();
  const double tol = 1e-8 * out.singular_values(0);
  out.rank = static_cast<int>((out.singular_values.array() > tol).count());
  out.null_space_dim = out.parameters - out.rank;
  return out;
}

}  // namespace magcal
