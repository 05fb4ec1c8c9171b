#include "magcal/estimate/fit_data.h"

#include <cmath>
#include <string>
#include <unordered_map>

#include "magcal/common/angles.h"
#include "magcal/common/error.h"

namespace magcal {

std::vector<std::size_t> RowsWithRole(const SampleTable& table, SegmentRole role) {
  std::unordered_map<int, SegmentRole> roles;
  for (const Segment& s : table.segments) roles[s.id] = s.role;
  std::vector<std::size_t> out;
  out.reserve(table.rows.size());
  // Rows of a segment are normally contiguous: look a segment up when it changes.
  int last_id = 0;
  bool have_last = false, take = false;
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const int id = table.rows[i].segment;
    if (!have_last || id != last_id) {
      const auto it = roles.find(id);
      take = it != roles.end() && it->second == role;
      last_id = id;
      have_last = true;
    }
    if (take) out.push_back(i);
  }
  return out;
}

void RequireFinite(const SampleTable& table, std::span<const std::size_t> rows) {
  for (const std::size_t i : rows) {
    const Sample& s = table.rows[i];
    const bool angles_ok =
        !table.attitudes_known ||
        (std::isfinite(s.yaw_deg) && std::isfinite(s.pitch_deg) && std::isfinite(s.roll_deg));
    if (!angles_ok || !s.v.allFinite()) {
      throw Error(ErrorKind::kUnprocessable,
                  "sample row " + std::to_string(i) +
                      " has a value that is not a finite number; remove or repair that row",
                  "/samples/rows/" + std::to_string(i));
    }
  }
}

void CachedSinCos::Update(double deg) {
  if (valid_ && deg == deg_) return;
  const double rad = DegToRad(deg);
  s_ = std::sin(rad);
  c_ = std::cos(rad);
  deg_ = deg;
  valid_ = true;
}

Eigen::Vector3d BodyFieldEvaluator::operator()(const Sample& s, double pitch_zero_deg) {
  yaw_.Update(s.yaw_deg);
  pitch_.Update(s.pitch_deg + pitch_zero_deg);
  roll_.Update(s.roll_deg);
  // C = Rx(γ)·Rz(α)·Ry(β) applied factor by factor (docs/spec/model.md §2.1).
  const double cb = yaw_.cos(), sb = yaw_.sin();
  const double u0 = cb * b_(0) - sb * b_(2), u1 = b_(1), u2 = sb * b_(0) + cb * b_(2);
  const double ca = pitch_.cos(), sa = pitch_.sin();
  const double w0 = ca * u0 + sa * u1, w1 = -sa * u0 + ca * u1, w2 = u2;
  const double cg = roll_.cos(), sg = roll_.sin();
  return {w0, cg * w1 + sg * w2, -sg * w1 + cg * w2};
}

}  // namespace magcal
