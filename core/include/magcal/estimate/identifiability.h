#pragma once
// Identifiability of the known-attitude model (docs/spec/model.md §7.3): the rank of
// the Jacobian of the residuals V_k − M·R(ω)·C(β_k+β0, α_k+α0, γ_k+γ0)·b(F,I,D) − c
// with respect to a parameter set. The base set is M (9), c (3), I, D (14
// parameters, F held); each extra parameter is added on its own. The null
// space dimension is the number of singular values of the column-normalised
// Jacobian below 1e-8 of the largest.

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <string_view>

#include "magcal/common/samples.h"
#include "magcal/model/frames.h"
#include "magcal/model/sensor_model.h"

namespace magcal {

enum class ExtraParameter {
  kNone,              ///< M, c, I, D (F fixed)
  kTotalField,        ///< + F
  kMountingRotation,  ///< + R_m = R(ω), 3 parameters, as M·R_m
  kYawZero,           ///< + β0
  kRollZero,          ///< + γ0
  kPitchZero,         ///< + α0
};

std::string_view ToString(ExtraParameter p);

struct Identifiability {
  int parameters = 0;  ///< columns of the Jacobian
  int rank = 0;
  int null_space_dim = 0;           ///< parameters − rank
  Eigen::VectorXd singular_values;  ///< of the column-normalised Jacobian, descending
};

/// Evaluates the Jacobian at `model` and `reference` (all zeros and ω = 0) over
/// the given rows (attitudes must be known).
Identifiability AnalyseIdentifiability(const SampleTable& table, std::span<const std::size_t> rows,
                                       const ReferenceField& reference, const SensorModel& model,
                                       ExtraParameter extra);

}  // namespace magcal
