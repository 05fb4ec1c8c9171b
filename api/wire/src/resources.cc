// Renderers of the API answers and the parameter digest (resources.h); the client-side
// parsers are in resources_parse.cc.

#include "magcal/wire/resources.h"

#include <Eigen/LU>
#include <cmath>

#include "magcal/common/digest.h"
#include "magcal/common/error.h"
#include "magcal/common/words.h"
#include "magcal/model/sensor_model.h"
#include "magcal/wire/validation.h"

namespace magcal::wire {

using nlohmann::json;

json MatrixJson(const Matrix3& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}
json VectorJson(const Vector3& v) { return json::array({v(0), v(1), v(2)}); }
json CovarianceJson(const ParameterCovariance& c) {
  json rows = json::array();
  for (int r = 0; r < 12; ++r) {
    json row = json::array();
    for (int k = 0; k < 12; ++k) row.push_back(c(r, k));
    rows.push_back(std::move(row));
  }
  return rows;
}
json ToJson(const ReferenceFieldDoc& f) {
  return {{"source", f.source},
          {"north_nT", f.north_nT},
          {"east_nT", f.east_nT},
          {"down_nT", f.down_nT},
          {"total_nT", f.total_nT},
          {"inclination_deg", f.inclination_deg},
          {"declination_deg", f.declination_deg}};
}

namespace {

json TemperatureJson(const TemperatureStats& t) {
  return {{"min_C", t.min_C}, {"mean_C", t.mean_C}, {"max_C", t.max_C}, {"samples", t.samples}};
}
json FiguresJson(const ErrorFigures& f) {
  json out = {{"rms", f.rms}, {"max", f.max}};
  if (f.p95) out["p95"] = *f.p95;
  return out;
}
json BeforeAfterJson(const BeforeAfter& b) {
  return {{"before", FiguresJson(b.before)}, {"after", FiguresJson(b.after)}};
}

/// Reads members with pointers; the first problem throws ValidationError (400).
bool AllFinite(const json& j) {
  switch (j.type()) {
    case json::value_t::number_float:
      return std::isfinite(j.get<double>());
    case json::value_t::array:
    case json::value_t::object:
      for (const auto& e : j) {
        if (!AllFinite(e)) return false;
      }
      return true;
    default:
      return true;
  }
}

}  // namespace

void DeriveStagedTerms(CalibrationParameters& p) {
  const StagedParameters staged = StagedParameters::FromModel(SensorModel{p.matrix, p.offset});
  p.sensitivity = staged.gain;
  // A unit row of a zero row is 0/0: null, with the reason (docs/spec/model.md §9.4).
  static constexpr std::string_view kAxes[] = {"X", "Y", "Z"};
  std::vector<std::string_view> zero_rows;
  for (int row = 0; row < 3; ++row)
    if (!(staged.gain(row) > 0.0)) zero_rows.push_back(kAxes[row]);
  auto entry = [&](int row, int col) -> std::optional<double> {
    if (staged.gain(row) > 0.0) return staged.unit_rows(row, col);
    return std::nullopt;
  };
  p.misalignment = Misalignment{};
  p.misalignment.a21 = entry(1, 0);
  p.misalignment.a31 = entry(2, 0);
  p.misalignment.a12 = entry(0, 1);
  if (zero_rows.size() == 1) {
    p.misalignment.reason = "The " + std::string(zero_rows[0]) +
                            " row of the matrix is zero (an output that does not respond to the "
                            "field): its unit row has no direction.";
  } else if (!zero_rows.empty()) {
    p.misalignment.reason = "The " + CommaList(zero_rows) +
                            " rows of the matrix are zero (outputs that do not respond to the "
                            "field): their unit rows have no direction.";
  }
}

// ------------------------------------------------------------------ renderers

namespace {
json NoiseModelJson(const NoiseModelDoc& n) {
  json out = {{"sensor_noise", n.sensor_noise},
              {"angle_sigma_deg", n.angle_sigma_deg},
              {"angle_sigma_source", n.angle_sigma_source}};
  if (n.angle_sigma_estimated_deg) out["angle_sigma_estimated_deg"] = *n.angle_sigma_estimated_deg;
  return out;
}

json MisalignmentJson(const Misalignment& m) {
  auto entry = [](const std::optional<double>& x) { return x ? json(*x) : json(nullptr); };
  json out = {{"a21", entry(m.a21)}, {"a31", entry(m.a31)}, {"a12", entry(m.a12)}};
  if (!m.reason.empty()) out["reason"] = m.reason;
  return out;
}
}  // namespace

nlohmann::json ToJson(const FieldAnswer& a) {
  return {{"model", a.model},
          {"date", a.date},
          {"decimal_year", a.decimal_year},
          {"latitude_deg", a.latitude_deg},
          {"longitude_deg", a.longitude_deg},
          {"altitude_m", a.altitude_m},
          {"north_nT", a.north_nT},
          {"east_nT", a.east_nT},
          {"down_nT", a.down_nT},
          {"horizontal_nT", a.horizontal_nT},
          {"total_nT", a.total_nT},
          {"inclination_deg", a.inclination_deg},
          {"declination_deg", a.declination_deg},
          {"secular_variation",
           {{"north_nT_per_year", a.secular_variation.north_nT_per_year},
            {"east_nT_per_year", a.secular_variation.east_nT_per_year},
            {"down_nT_per_year", a.secular_variation.down_nT_per_year}}}};
}

nlohmann::json ToJson(const CalibrationResource& r) {
  const auto& p = r.parameters;
  json parameters = {{"unit", p.unit},
                     {"matrix", MatrixJson(p.matrix)},
                     {"offset", VectorJson(p.offset)},
                     {"sensitivity", VectorJson(p.sensitivity)},
                     {"misalignment", MisalignmentJson(p.misalignment)}};
  if (p.estimated_field) {
    parameters["estimated_field"] = {{"inclination_deg", p.estimated_field->inclination_deg},
                                     {"declination_deg", p.estimated_field->declination_deg}};
  }
  const auto& q = r.quality;
  json gates = json::array();
  for (const auto& g : q.gates) {
    json gate = {{"name", g.name},
                 {"passed", g.passed},
                 {"judged", g.judged},
                 {"value", g.value},
                 {"limit", g.limit}};
    if (!g.reason.empty()) gate["reason"] = g.reason;
    gates.push_back(std::move(gate));
  }
  json quality = {{"passed", q.passed},
                  {"gates", gates},
                  {"reasons", q.reasons},
                  {"field_error_nT", BeforeAfterJson(q.field_error_nT)},
                  {"evaluated_on", q.evaluated_on},
                  {"samples_used", q.samples_used},
                  {"outliers_rejected", q.outliers_rejected}};
  if (q.roll_error_deg) quality["roll_error_deg"] = BeforeAfterJson(*q.roll_error_deg);
  if (q.evaluation_samples) quality["evaluation_samples"] = *q.evaluation_samples;
  if (q.evaluation_outliers) quality["evaluation_outliers"] = *q.evaluation_outliers;
  if (q.solver) {
    quality["solver"] = {{"termination", q.solver->termination},
                         {"iterations", q.solver->iterations},
                         {"initial_cost", q.solver->initial_cost},
                         {"final_cost", q.solver->final_cost},
                         {"converged", q.solver->converged}};
  }
  if (q.noise_model) quality["noise_model"] = NoiseModelJson(*q.noise_model);
  if (q.parameter_std) {
    quality["parameter_std"] = {{"matrix", MatrixJson(q.parameter_std->matrix)},
                                {"offset", VectorJson(q.parameter_std->offset)}};
  }
  if (q.parameter_covariance)
    quality["parameter_covariance"] = CovarianceJson(*q.parameter_covariance);
  json out = {{"id", r.id},
              {"serial", r.serial},
              {"status", r.status},
              {"created_at", r.created_at},
              {"station_id", r.station_id},
              {"method", r.method},
              {"reference_field", ToJson(r.reference_field)},
              {"parameters", parameters},
              {"quality", quality}};
  // A rejected calibration has no parameter-set version (docs/spec/api.md: it never becomes
  // current).
  out["version"] = r.version ? json(*r.version) : json(nullptr);
  if (r.station_status) {
    const StationStatusDoc& st = *r.station_status;
    out["station_status"] = {{"status", st.status},
                             {"policy", st.policy},
                             {"run_kind", st.run_kind},
                             {"summary", st.summary},
                             {"check_standard_overdue", st.check_standard_overdue}};
  }
  if (r.temperature) out["temperature"] = TemperatureJson(*r.temperature);
  return out;
}

nlohmann::json ToJson(const ParameterSet& s) {
  json out = {{"serial", s.serial},
              {"version", s.version},
              {"calibration_id", s.calibration_id},
              {"created_at", s.created_at},
              {"unit", s.unit},
              {"matrix", MatrixJson(s.matrix)},
              {"offset", VectorJson(s.offset)},
              {"compensation_matrix", MatrixJson(s.compensation_matrix)},
              {"digest", s.digest}};
  if (s.temperature) out["temperature"] = ToJson(*s.temperature);
  return out;
}

nlohmann::json ToJson(const ThermalBlock& b) {
  return {{"t0_C", b.t0_C},
          {"range_C", {b.min_C, b.max_C}},
          {"order", b.order},
          {"coefficients", b.coefficients},
          {"std", b.std}};
}

nlohmann::json ToJson(const Problem& p) {
  json out = {{"type", p.type}, {"title", p.title}, {"status", p.status}, {"detail", p.detail}};
  if (!p.instance.empty()) out["instance"] = p.instance;
  if (!p.errors.empty()) {
    json errors = json::array();
    for (const auto& e : p.errors) {
      json item = {{"message", e.message}};
      if (!e.parameter.empty()) {
        item["parameter"] = e.parameter;
      } else {
        item["pointer"] = e.pointer;
      }
      errors.push_back(std::move(item));
    }
    out["errors"] = std::move(errors);
  }
  if (p.errors_omitted > 0) out["errors_omitted"] = p.errors_omitted;
  return out;
}

void AppendErrors(Problem& problem, const std::vector<FieldError>& errors, std::size_t omitted) {
  for (const auto& e : errors) problem.errors.push_back({e.pointer, e.parameter, e.message});
  problem.errors_omitted += omitted;
}

namespace {
template <typename T>
nlohmann::json PageJson(const Page<T>& page) {
  json items = json::array();
  for (const auto& item : page.items) items.push_back(ToJson(item));
  json out = {{"items", std::move(items)}};
  if (page.next_page_token) out["next_page_token"] = *page.next_page_token;
  return out;
}
}  // namespace

nlohmann::json ToJson(const Page<CalibrationResource>& page) { return PageJson(page); }
nlohmann::json ToJson(const Page<ParameterSet>& page) { return PageJson(page); }

std::string Dump(const nlohmann::json& document) {
  // nlohmann prints NaN and infinities as null; a number that silently turns into
  // null on the wire is worse than a loud failure here.
  if (!AllFinite(document)) {
    throw magcal::Error(ErrorKind::kInternal, "A rendered answer contains a NaN or infinity.");
  }
  return document.dump();
}

// ------------------------------------------------------------- parameter digest

std::string CanonicalParameterJson(const ParameterSet& set) {
  // nlohmann's default object is a std::map: keys come out sorted bytewise.
  json canonical = {{"matrix", MatrixJson(set.matrix)},
                    {"offset", VectorJson(set.offset)},
                    {"serial", set.serial},
                    {"unit", set.unit},
                    {"version", set.version}};
  if (set.temperature) canonical["temperature"] = ToJson(*set.temperature);
  return canonical.dump();
}

std::string ParameterDigest(const ParameterSet& set) {
  return "sha256:" + Sha256Hex(CanonicalParameterJson(set));
}

ParameterSet MakeParameterSet(std::string serial, std::int64_t version, std::string calibration_id,
                              std::string created_at, std::string unit, const Matrix3& matrix,
                              const Vector3& offset) {
  return MakeParameterSet(std::move(serial), version, std::move(calibration_id),
                          std::move(created_at), std::move(unit), matrix, offset, std::nullopt);
}

ParameterSet MakeParameterSet(std::string serial, std::int64_t version, std::string calibration_id,
                              std::string created_at, std::string unit, const Matrix3& matrix,
                              const Vector3& offset, std::optional<ThermalBlock> temperature) {
  ParameterSet set;
  set.temperature = std::move(temperature);
  set.serial = std::move(serial);
  set.version = version;
  set.calibration_id = std::move(calibration_id);
  set.created_at = std::move(created_at);
  set.unit = std::move(unit);
  set.matrix = matrix;
  set.offset = offset;
  const Eigen::FullPivLU<Matrix3> lu(matrix);
  if (!matrix.allFinite() || !offset.allFinite() || !lu.isInvertible()) {
    throw magcal::Error(ErrorKind::kInternal, "The parameter matrix of " + set.serial +
                                                  " version " + std::to_string(version) +
                                                  " is singular or not finite.");
  }
  set.compensation_matrix = lu.inverse();
  set.digest = ParameterDigest(set);
  return set;
}

bool VerifyParameterDigest(const ParameterSet& set) {
  return ConstantTimeEquals(set.digest, ParameterDigest(set));
}

std::string ParameterETag(const ParameterSet& set) { return "\"" + set.digest + "\""; }

}  // namespace magcal::wire
