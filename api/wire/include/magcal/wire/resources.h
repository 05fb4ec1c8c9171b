#pragma once
// The answers of the API (docs/spec/api.md), as plain wire structs with renderers
// (server side) and parsers (client side). Doubles are printed in the
// shortest form that parses back to the same double (nlohmann-json's dump),
// so every number round-trips exactly. The adapters from core result types
// live in from_core.h; clients need only this header.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/common/samples.h"
#include "magcal/estimate/gate.h"
#include "magcal/model/sensor_model.h"
#include "magcal/model/site.h"

namespace magcal::wire {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;

// ---------------------------------------------------------------- GET /v1/field
/// Secular variation of the NED components, nT per year.
struct SecularVariation {
  double north_nT_per_year = 0.0;
  double east_nT_per_year = 0.0;
  double down_nT_per_year = 0.0;
  friend bool operator==(const SecularVariation&, const SecularVariation&) = default;
};

/// The answer of GET /v1/field (key names exactly as docs/spec/api.md).
struct FieldAnswer {
  std::string model;  ///< igrf14 | igrf13 | wmm2025
  std::string date;   ///< as asked
  double decimal_year = 0.0;
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double altitude_m = 0.0;
  double north_nT = 0.0;
  double east_nT = 0.0;
  double down_nT = 0.0;
  double horizontal_nT = 0.0;
  double total_nT = 0.0;
  double inclination_deg = 0.0;  ///< positive down
  double declination_deg = 0.0;  ///< positive east
  SecularVariation secular_variation;
  friend bool operator==(const FieldAnswer&, const FieldAnswer&) = default;
};

// ------------------------------------------------------ the calibration resource
/// The reference field a calibration used (`reference_field`): the core type.
using ReferenceFieldDoc = magcal::ReferenceFieldUsed;

/// The paper's cross-axis terms of the unit-row matrix U (docs/spec/model.md §4.5, §6).
/// Unit-row entries (docs/spec/model.md §4.5); null on the wire, with `reason`, where
/// a row of M is zero and so has no direction (a dead output, §9.4).
struct Misalignment {
  std::optional<double> a21 = 0.0;
  std::optional<double> a31 = 0.0;
  std::optional<double> a12 = 0.0;
  std::string reason;  ///< why an entry is null; empty when none is
  friend bool operator==(const Misalignment&, const Misalignment&) = default;
};

/// Field direction estimated by the solver (docs/spec/model.md §7.2), when it estimated one.
struct EstimatedField {
  double inclination_deg = 0.0;
  double declination_deg = 0.0;
  friend bool operator==(const EstimatedField&, const EstimatedField&) = default;
};

/// `parameters` of the calibration resource. V = matrix · B_body + offset.
struct CalibrationParameters {
  std::string unit;                       ///< output unit
  Matrix3 matrix = Matrix3::Identity();   ///< output units per nT
  Vector3 offset = Vector3::Zero();       ///< output units
  Vector3 sensitivity = Vector3::Ones();  ///< L_i = |row i of matrix|, output units per nT
  Misalignment misalignment;
  std::optional<EstimatedField> estimated_field;
  bool operator==(const CalibrationParameters&) const = default;
};

/// Fills sensitivity and misalignment from matrix (M = diag(L) · U).
void DeriveStagedTerms(CalibrationParameters& parameters);

/// One quality gate: magcal::Gate (magcal/estimate/gate.h), the same on the wire.
using magcal::Gate;

/// The JSON shape of calib::ErrorStats: no count, and p95 absent in older answers.
struct ErrorFigures {
  double rms = 0.0;
  double max = 0.0;           ///< max |error|
  std::optional<double> p95;  ///< 95th percentile of |error| (absent in older answers)
  friend bool operator==(const ErrorFigures&, const ErrorFigures&) = default;
};
struct BeforeAfter {
  ErrorFigures before;  ///< per-axis scale and offset (docs/spec/model.md §9 (2))
  ErrorFigures after;   ///< full 12-parameter compensation
  friend bool operator==(const BeforeAfter&, const BeforeAfter&) = default;
};

/// Standard deviations of the estimated matrix and offset.
struct ParameterStd {
  Matrix3 matrix = Matrix3::Zero();
  Vector3 offset = Vector3::Zero();
  bool operator==(const ParameterStd&) const = default;
};

/// `quality.solver`: how the iterative solver of the fit ended (robust and
/// ellipsoid methods; Ceres' Summary).
struct SolverDoc {
  std::string termination;  ///< "CONVERGENCE", "NO_CONVERGENCE", "FAILURE", ...
  std::int64_t iterations = 0;
  double initial_cost = 0.0;  ///< ½ Σ r² with the loss applied, r in noise sigmas
  double final_cost = 0.0;
  bool converged = false;
  friend bool operator==(const SolverDoc&, const SolverDoc&) = default;
};

/// `quality.noise_model`: the noise the gates judged the residuals against.
struct NoiseModelDoc {
  double sensor_noise = 0.0;       ///< one output sample, output units
  double angle_sigma_deg = 0.0;    ///< per-setting turntable angle error, degrees
  std::string angle_sigma_source;  ///< "declared" (request) or "estimated" (from the data)
  /// With a declared σ: what the data show, degrees (the angle_sigma gate, model.md §9.3).
  std::optional<double> angle_sigma_estimated_deg;
  friend bool operator==(const NoiseModelDoc&, const NoiseModelDoc&) = default;
};

/// `quality` of the calibration resource: the verdict.
struct Quality {
  bool passed = false;
  std::vector<Gate> gates;
  std::vector<std::string> reasons;  ///< one sentence per failed gate
  BeforeAfter field_error_nT;
  std::optional<BeforeAfter> roll_error_deg;  ///< absent for attitude-free data
  std::string evaluated_on;                   ///< "validate" or "fit"
  /// Evaluation samples the figures cover (inliers) and those left out as
  /// outliers (absent in older answers).
  std::optional<std::int64_t> evaluation_samples;
  std::optional<std::int64_t> evaluation_outliers;
  std::optional<SolverDoc> solver;
  std::optional<NoiseModelDoc> noise_model;
  std::optional<ParameterStd> parameter_std;
  /// `quality.parameter_covariance`: the 12×12 covariance of M (row by row) and c,
  /// whose diagonal gives parameter_std (docs/spec/model.md §18.2); robust and linear.
  std::optional<ParameterCovariance> parameter_covariance;
  std::int64_t samples_used = 0;
  std::int64_t outliers_rejected = 0;
  bool operator==(const Quality&) const = default;
};

/// `station_status`: the station's control status when the calibration was stored
/// (docs/spec/api.md §3, model.md §16.3); absent for a calibration that named no station.
struct StationStatusDoc {
  std::string status;    ///< "baseline" | "in_control" | "warning" | "out_of_control"
  std::string policy;    ///< "flag" | "hold"
  std::string run_kind;  ///< "check_standard" | "production"
  std::string summary;   ///< the status and its first causes in words
  bool check_standard_overdue = false;
  bool operator==(const StationStatusDoc&) const = default;
};

/// GET /v1/calibrations/{id} and the 201 answer of a submission.
struct CalibrationResource {
  std::string id;
  std::string serial;
  std::optional<std::int64_t> version;  ///< none (JSON null) for a rejected calibration
  std::string status;                   ///< "accepted" | "rejected"
  std::string created_at;               ///< UTC timestamp "2026-12-13T08:00:00Z"
  std::string station_id;
  std::string method;  ///< the method actually used (auto resolved)
  ReferenceFieldDoc reference_field;
  CalibrationParameters parameters;
  Quality quality;
  std::optional<StationStatusDoc> station_status;
  /// `temperature`: min, mean and max of the fit samples' temperature_C (absent when
  /// the run recorded none; docs/spec/model.md §18.1).
  std::optional<TemperatureStats> temperature;
  bool operator==(const CalibrationResource&) const = default;
};

// --------------------------------------------------- GET /v1/sensors/{s}/parameters
/// `temperature` of a thermal parameter set (docs/spec/api.md §4.3, model.md §18): each of
/// the 12 parameters (M row by row, then c) is θ_i(T) = Σ_k coefficients[i][k] (T − t0_C)^k
/// over [min_C, max_C]; coefficients[i][0] is the set's matrix/offset entry (the value at T₀).
struct ThermalBlock {
  double t0_C = 20.0;
  double min_C = 20.0;                            ///< range_C[0]
  double max_C = 20.0;                            ///< range_C[1]
  int order = 1;                                  ///< p: each row holds p + 1 coefficients
  std::vector<std::vector<double>> coefficients;  ///< 12 rows of order + 1
  std::vector<std::vector<double>> std;           ///< one standard deviation of each, same shape
  bool operator==(const ThermalBlock&) const = default;
};
/// The block's JSON: {"t0_C", "range_C": [min, max], "order", "coefficients", "std"}.
nlohmann::json ToJson(const ThermalBlock& block);
/// Parses and checks a block (shape, order 1 or 2, finite numbers, min ≤ max); throws
/// ValidationError naming the pointer under `pointer`.
ThermalBlock ThermalBlockFromJson(const nlohmann::json& document,
                                  const std::string& pointer = "/temperature");

/// The parameter answer. compensation_matrix = matrix⁻¹ (nT per output unit).
struct ParameterSet {
  std::string serial;
  std::int64_t version = 0;
  std::string calibration_id;
  std::string created_at;
  std::string unit;
  Matrix3 matrix = Matrix3::Identity();
  Vector3 offset = Vector3::Zero();
  Matrix3 compensation_matrix = Matrix3::Identity();
  std::string digest;  ///< "sha256:<64 hex>" of CanonicalParameterJson
  /// Present for a thermal set only; then calibration_id is the thermal set's id.
  std::optional<ThermalBlock> temperature;
  bool operator==(const ParameterSet&) const = default;
};

/// The canonical parameter JSON that the digest (and the strong ETag) is taken of:
/// the compact nlohmann-json dump (no spaces, keys sorted bytewise) of
///   {"matrix":[[m00,m01,m02],[m10,m11,m12],[m20,m21,m22]],
///    "offset":[c0,c1,c2],"serial":"<serial>","unit":"<unit>","version":<int>}
/// with every double in nlohmann-json 3.11's shortest round-trip form
/// (e.g. 1.0, -0.000125, 1e-05, 2.5313). The serial and version are part of it
/// so two different parameter answers never share a strong ETag. A thermal set's
/// canonical JSON also holds its "temperature" block (ToJson(ThermalBlock)), between
/// "serial" and "unit" in the sorted order; a set without one is exactly the form above.
std::string CanonicalParameterJson(const ParameterSet& set);
/// "sha256:" + lower-case hex SHA-256 of CanonicalParameterJson(set).
std::string ParameterDigest(const ParameterSet& set);
/// A complete ParameterSet: compensation_matrix = matrix⁻¹ and digest filled.
/// Throws magcal::Error(kInternal) when matrix is singular (never for a stored set).
ParameterSet MakeParameterSet(std::string serial, std::int64_t version, std::string calibration_id,
                              std::string created_at, std::string unit, const Matrix3& matrix,
                              const Vector3& offset);
/// The same for a thermal set: `temperature` is part of the digest.
ParameterSet MakeParameterSet(std::string serial, std::int64_t version, std::string calibration_id,
                              std::string created_at, std::string unit, const Matrix3& matrix,
                              const Vector3& offset, std::optional<ThermalBlock> temperature);
/// True when set.digest equals ParameterDigest(set) (constant-time compare).
bool VerifyParameterDigest(const ParameterSet& set);
/// The strong ETag value: the digest in double quotes.
std::string ParameterETag(const ParameterSet& set);

// ---------------------------------------------------------------- problems, pages
struct FieldError;  // validation.h

/// RFC 9457 problem details (application/problem+json).
struct Problem {
  std::string type = "about:blank";
  std::string title;
  int status = 500;
  std::string detail;
  std::string instance;  ///< e.g. the request path or "urn:request:<id>"
  struct Item {
    std::string pointer;    ///< RFC 6901, into the body
    std::string parameter;  ///< query parameter, when the problem is in the query
    std::string message;
    bool operator==(const Item&) const = default;
  };
  std::vector<Item> errors;
  std::size_t errors_omitted = 0;  ///< rendered as "errors_omitted" when > 0
  bool operator==(const Problem&) const = default;
};
/// Copies the listed errors of a ValidationError into a Problem.
void AppendErrors(Problem& problem, const std::vector<FieldError>& errors, std::size_t omitted);

/// A page of a list (newest first). next_page_token absent on the last page.
template <typename T>
struct Page {
  std::vector<T> items;
  std::optional<std::string> next_page_token;
  bool operator==(const Page&) const = default;
};

// ---------------------------------------------------------------- JSON
nlohmann::json ToJson(const FieldAnswer& answer);
nlohmann::json ToJson(const CalibrationResource& resource);
nlohmann::json ToJson(const ParameterSet& set);
nlohmann::json ToJson(const Problem& problem);
nlohmann::json ToJson(const Page<CalibrationResource>& page);
nlohmann::json ToJson(const Page<ParameterSet>& page);

/// A 3×3 matrix as rows, a 3-vector, a 12×12 covariance as rows (the resources' forms).
nlohmann::json MatrixJson(const Matrix3& m);
nlohmann::json VectorJson(const Vector3& v);
nlohmann::json CovarianceJson(const ParameterCovariance& c);
/// `reference_field` as the calibration resource has it.
nlohmann::json ToJson(const ReferenceFieldDoc& field);
/// Serialised body (compact). Renders only finite numbers: a NaN or infinity
/// in a value is a bug and throws magcal::Error(kInternal).
std::string Dump(const nlohmann::json& document);

// Client-side parsers. Throw ValidationError (400) naming the pointer of the
// first missing or mistyped member; unknown members are ignored (forward
// compatibility: the server may add members).
FieldAnswer ParseFieldAnswer(std::string_view body);
CalibrationResource ParseCalibrationResource(std::string_view body);
ParameterSet ParseParameterSet(std::string_view body);  ///< does not verify the digest
Problem ParseProblem(std::string_view body);
Page<CalibrationResource> ParseCalibrationPage(std::string_view body);
Page<ParameterSet> ParseParameterPage(std::string_view body);

FieldAnswer FieldAnswerFromJson(const nlohmann::json& document);
CalibrationResource CalibrationResourceFromJson(const nlohmann::json& document);
ParameterSet ParameterSetFromJson(const nlohmann::json& document);

}  // namespace magcal::wire
