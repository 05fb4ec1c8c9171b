#pragma once
// Templated residuals of the robust fit (private to core/src/estimate).
// Parameter blocks: m[9] = M·F row-major (output units per unit field, O(1)),
// c[3] (output units), id[2] = (I, D) radians, a0[1] = pitch zero, radians.

#include <Eigen/Core>
#include <cmath>

#include "magcal/common/angles.h"
#include "magcal/common/samples.h"
#include "magcal/estimate/sweep_summary.h"
#include "magcal/model/frames.h"
#include "magcal/model/sensor_model.h"

namespace magcal::detail {

template <typename T>
Mat3<T> MatrixFromBlock(const T* m) {
  Mat3<T> out;
  out << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return out;
}

/// One sample at a fixed attitude: 3 residuals.
struct SampleResidual {
  double yaw_rad, pitch_rad, roll_rad;
  Eigen::Vector3d v;
  double inv_sigma;

  /// The unit field direction in the body frame: the part that depends on id and a0.
  /// NavToBody · u, as matrix-vector products (RotX(roll) · RotZ(pitch) · RotY(yaw)).
  template <typename T>
  Vec3<T> Body(const T& incl, const T& decl, const T& a0) const {
    const Vec3<T> u = FieldNseFromFid(T(1.0), incl, decl);
    return RotX(T(roll_rad)) * (RotZ(T(pitch_rad) + a0) * (RotY(T(yaw_rad)) * u));
  }

  template <typename T>
  bool operator()(const T* m, const T* c, const T* id, const T* a0, T* r) const {
    const Vec3<T> body = Body(id[0], id[1], a0[0]);
    const Vec3<T> pred = MatrixFromBlock(m) * body + Vec3<T>(c[0], c[1], c[2]);
    for (int i = 0; i < 3; ++i) r[i] = (T(v(i)) - pred(i)) * T(inv_sigma);
    return true;
  }
};

/// One sweep through its harmonic summary: 9 residuals R (â_i − p_i) / σ.
/// C(t) = A0 + cos t A1 + sin t A2 for the swept angle t, so the predicted
/// harmonic of axis i is p_i = (m_i·A0 u + c_i, m_i·A1 u, m_i·A2 u).
struct SweepResidual {
  SegmentKind kind;
  double yaw_rad, pitch_rad, roll_rad;  // fixed angles (swept one unused)
  Eigen::Matrix3d coefficients;         // row i: a0, a1, a2 of axis i
  Eigen::Matrix3d sqrt_gram;            // R, G = RᵀR
  double inv_sigma;

  /// k[l] = A_l u: the part that depends on id and a0.
  template <typename T>
  void Harmonics(const T& incl, const T& decl, const T& a0, Vec3<T> k[3]) const {
    const Vec3<T> u = FieldNseFromFid(T(1.0), incl, decl);
    switch (kind) {
      case SegmentKind::kRollSweep: {
        const Vec3<T> w = RotZ(T(pitch_rad) + a0) * (RotY(T(yaw_rad)) * u);
        k[0] = Vec3<T>(w(0), T(0), T(0));
        k[1] = Vec3<T>(T(0), w(1), w(2));
        k[2] = Vec3<T>(T(0), w(2), -w(1));
        return;
      }
      case SegmentKind::kYawSweep: {
        const Mat3<T> p = RotX(T(roll_rad)) * RotZ(T(pitch_rad) + a0);
        k[0] = p * Vec3<T>(T(0), u(1), T(0));
        k[1] = p * Vec3<T>(u(0), T(0), u(2));
        k[2] = p * Vec3<T>(-u(2), T(0), u(0));
        return;
      }
      case SegmentKind::kPitchSweep:
      case SegmentKind::kStatic: {
        using std::cos;
        using std::sin;
        const Vec3<T> y = RotY(T(yaw_rad)) * u;
        const Vec3<T> z0(T(0), T(0), y(2)), z1(y(0), y(1), T(0)), z2(y(1), -y(0), T(0));
        const T ca = cos(a0), sa = sin(a0);
        const Mat3<T> x = RotX(T(roll_rad));
        k[0] = x * z0;
        k[1] = x * (ca * z1 + sa * z2);
        k[2] = x * (ca * z2 - sa * z1);
        return;
      }
    }
    k[0] = k[1] = k[2] = Vec3<T>::Zero();  // not a segment kind
  }

  template <typename T>
  bool operator()(const T* m, const T* c, const T* id, const T* a0, T* r) const {
    Vec3<T> k[3];  // A0 u, A1 u, A2 u
    Harmonics(id[0], id[1], a0[0], k);
    const Mat3<T> mm = MatrixFromBlock(m);
    for (int i = 0; i < 3; ++i) {
      const Vec3<T> p(mm.row(i).dot(k[0]) + c[i], mm.row(i).dot(k[1]), mm.row(i).dot(k[2]));
      const Vec3<T> e =
          Vec3<T>(T(coefficients(i, 0)), T(coefficients(i, 1)), T(coefficients(i, 2))) - p;
      const Vec3<T> w = sqrt_gram.cast<T>() * e;
      for (int j = 0; j < 3; ++j) r[3 * i + j] = w(j) * T(inv_sigma);
    }
    return true;
  }
};

// The parameter blocks of a model, and the residual functors of rows and sweeps.
struct Params {
  double m[9];
  double c[3];
  double id[2];
  double a0[1];
};

inline Params ParamsFrom(const SensorModel& model, double f, double incl, double decl, double a0) {
  Params p{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) p.m[3 * i + j] = model.matrix(i, j) * f;
    p.c[i] = model.offset(i);
  }
  p.id[0] = incl;
  p.id[1] = decl;
  p.a0[0] = a0;
  return p;
}

inline SensorModel ModelFrom(const Params& p, double f) {
  SensorModel model;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) model.matrix(i, j) = p.m[3 * i + j] / f;
    model.offset(i) = p.c[i];
  }
  return model;
}

inline SampleResidual MakeSample(const Sample& s, double inv_sigma) {
  return {DegToRad(s.yaw_deg), DegToRad(s.pitch_deg), DegToRad(s.roll_deg), s.v, inv_sigma};
}

inline SweepResidual MakeSweep(const SweepSummary& w, double inv_sigma) {
  return {w.kind,
          DegToRad(w.yaw_deg),
          DegToRad(w.pitch_deg),
          DegToRad(w.roll_deg),
          w.coefficients,
          w.sqrt_gram,
          inv_sigma};
}

/// Incl./decl. (radians) of a NSE field.
inline void DirectionOf(const Eigen::Vector3d& b, double* incl, double* decl) {
  const Eigen::Vector3d ned = NseToNed<double>(b);
  *incl = std::atan2(ned(2), std::hypot(ned(0), ned(1)));
  *decl = std::atan2(ned(1), ned(0));
}

}  // namespace magcal::detail
