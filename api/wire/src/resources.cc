// Renderers and client-side parsers of the API answers (resources.h).

#include "magcal/wire/resources.h"

#include <Eigen/LU>
#include <cmath>

#include "magcal/common/digest.h"
#include "magcal/common/error.h"
#include "magcal/model/sensor_model.h"
#include "magcal/wire/validation.h"

namespace magcal::wire {
namespace {

using nlohmann::json;

json MatrixJson(const Matrix3& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}
json VectorJson(const Vector3& v) { return json::array({v(0), v(1), v(2)}); }
json FiguresJson(const ErrorFigures& f) {
  json out = {{"rms", f.rms}, {"max", f.max}};
  if (f.p95) out["p95"] = *f.p95;
  return out;
}
json BeforeAfterJson(const BeforeAfter& b) {
  return {{"before", FiguresJson(b.before)}, {"after", FiguresJson(b.after)}};
}

/// Reads members with pointers; the first problem throws ValidationError (400).
class Doc {
 public:
  Doc(const json& node, std::string pointer) : node_(node), pointer_(std::move(pointer)) {
    if (!node_.is_object()) Fail(pointer_, "must be an object");
  }
  [[nodiscard]] bool Has(const char* name) const { return node_.contains(name); }
  [[nodiscard]] const json& At(const char* name) const {
    const auto it = node_.find(name);
    if (it == node_.end()) Fail(pointer_ + "/" + name, "is missing");
    return *it;
  }
  [[nodiscard]] Doc Object(const char* name) const { return {At(name), Ptr(name)}; }
  [[nodiscard]] double Number(const char* name) const { return NumberOf(At(name), Ptr(name)); }
  [[nodiscard]] std::int64_t Integer(const char* name) const {
    const json& v = At(name);
    if (!v.is_number_integer()) Fail(Ptr(name), "must be an integer");
    return v.get<std::int64_t>();
  }
  [[nodiscard]] bool Bool(const char* name) const {
    const json& v = At(name);
    if (!v.is_boolean()) Fail(Ptr(name), "must be true or false");
    return v.get<bool>();
  }
  [[nodiscard]] std::string String(const char* name) const {
    const json& v = At(name);
    if (!v.is_string()) Fail(Ptr(name), "must be a string");
    return v.get<std::string>();
  }
  [[nodiscard]] bool BoolOr(const char* name, bool fallback) const {
    return Has(name) ? Bool(name) : fallback;
  }
  [[nodiscard]] std::string StringOr(const char* name, std::string fallback) const {
    return Has(name) ? String(name) : std::move(fallback);
  }
  [[nodiscard]] Vector3 Vec(const char* name) const {
    const json& v = At(name);
    if (!v.is_array() || v.size() != 3) Fail(Ptr(name), "must be an array of 3 numbers");
    Vector3 out;
    for (std::size_t i = 0; i < 3; ++i) {
      out(static_cast<Eigen::Index>(i)) = NumberOf(v[i], Ptr(name) + "/" + std::to_string(i));
    }
    return out;
  }
  [[nodiscard]] Matrix3 Mat(const char* name) const {
    const json& v = At(name);
    if (!v.is_array() || v.size() != 3) Fail(Ptr(name), "must be 3 rows of 3 numbers");
    Matrix3 out;
    for (std::size_t r = 0; r < 3; ++r) {
      const json& row = v[r];
      const std::string rp = Ptr(name) + "/" + std::to_string(r);
      if (!row.is_array() || row.size() != 3) Fail(rp, "must be a row of 3 numbers");
      for (std::size_t c = 0; c < 3; ++c) {
        out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            NumberOf(row[c], rp + "/" + std::to_string(c));
      }
    }
    return out;
  }
  [[nodiscard]] std::string Ptr(const char* name) const { return pointer_ + "/" + name; }

  [[noreturn]] static void Fail(const std::string& pointer, const std::string& what) {
    throw ValidationError(
        {{pointer, "The member " + (pointer.empty() ? "/" : pointer) + " " + what + ".", {}, true}},
        0);
  }
  static double NumberOf(const json& v, const std::string& pointer) {
    if (!v.is_number()) Fail(pointer, "must be a number");
    return v.get<double>();
  }

 private:
  const json& node_;
  std::string pointer_;
};

ErrorFigures FiguresFrom(const Doc& d) {
  ErrorFigures f{d.Number("rms"), d.Number("max"), std::nullopt};
  if (d.Has("p95")) f.p95 = d.Number("p95");
  return f;
}
BeforeAfter BeforeAfterFrom(const Doc& d) {
  return {FiguresFrom(d.Object("before")), FiguresFrom(d.Object("after"))};
}

json ParseBody(std::string_view body) {
  json document = json::parse(body, nullptr, false);
  if (document.is_discarded()) {
    throw ValidationError({{"", "The answer is not valid JSON.", {}, true}}, 0);
  }
  return document;
}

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
  p.misalignment = {staged.unit_rows(1, 0), staged.unit_rows(2, 0), staged.unit_rows(0, 1)};
}

// ------------------------------------------------------------------ renderers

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
  json parameters = {
      {"unit", p.unit},
      {"matrix", MatrixJson(p.matrix)},
      {"offset", VectorJson(p.offset)},
      {"sensitivity", VectorJson(p.sensitivity)},
      {"misalignment",
       {{"a21", p.misalignment.a21}, {"a31", p.misalignment.a31}, {"a12", p.misalignment.a12}}}};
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
  if (q.noise_model) {
    quality["noise_model"] = {{"sensor_noise", q.noise_model->sensor_noise},
                              {"angle_sigma_deg", q.noise_model->angle_sigma_deg},
                              {"angle_sigma_source", q.noise_model->angle_sigma_source}};
  }
  if (q.parameter_std) {
    quality["parameter_std"] = {{"matrix", MatrixJson(q.parameter_std->matrix)},
                                {"offset", VectorJson(q.parameter_std->offset)}};
  }
  const auto& f = r.reference_field;
  json out = {{"id", r.id},
              {"serial", r.serial},
              {"status", r.status},
              {"created_at", r.created_at},
              {"station_id", r.station_id},
              {"method", r.method},
              {"reference_field",
               {{"source", f.source},
                {"north_nT", f.north_nT},
                {"east_nT", f.east_nT},
                {"down_nT", f.down_nT},
                {"total_nT", f.total_nT},
                {"inclination_deg", f.inclination_deg},
                {"declination_deg", f.declination_deg}}},
              {"parameters", parameters},
              {"quality", quality}};
  // A rejected calibration has no parameter-set version (API.md: it never becomes current).
  out["version"] = r.version ? json(*r.version) : json(nullptr);
  return out;
}

nlohmann::json ToJson(const ParameterSet& s) {
  return {{"serial", s.serial},
          {"version", s.version},
          {"calibration_id", s.calibration_id},
          {"created_at", s.created_at},
          {"unit", s.unit},
          {"matrix", MatrixJson(s.matrix)},
          {"offset", VectorJson(s.offset)},
          {"compensation_matrix", MatrixJson(s.compensation_matrix)},
          {"digest", s.digest}};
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
  const json canonical = {{"matrix", MatrixJson(set.matrix)},
                          {"offset", VectorJson(set.offset)},
                          {"serial", set.serial},
                          {"unit", set.unit},
                          {"version", set.version}};
  return canonical.dump();
}

std::string ParameterDigest(const ParameterSet& set) {
  return "sha256:" + Sha256Hex(CanonicalParameterJson(set));
}

ParameterSet MakeParameterSet(std::string serial, std::int64_t version, std::string calibration_id,
                              std::string created_at, std::string unit, const Matrix3& matrix,
                              const Vector3& offset) {
  ParameterSet set;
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

// ------------------------------------------------------------------ parsers

FieldAnswer FieldAnswerFromJson(const nlohmann::json& document) {
  const Doc d(document, "");
  FieldAnswer a;
  a.model = d.String("model");
  a.date = d.String("date");
  a.decimal_year = d.Number("decimal_year");
  a.latitude_deg = d.Number("latitude_deg");
  a.longitude_deg = d.Number("longitude_deg");
  a.altitude_m = d.Number("altitude_m");
  a.north_nT = d.Number("north_nT");
  a.east_nT = d.Number("east_nT");
  a.down_nT = d.Number("down_nT");
  a.horizontal_nT = d.Number("horizontal_nT");
  a.total_nT = d.Number("total_nT");
  a.inclination_deg = d.Number("inclination_deg");
  a.declination_deg = d.Number("declination_deg");
  const Doc sv = d.Object("secular_variation");
  a.secular_variation = {sv.Number("north_nT_per_year"), sv.Number("east_nT_per_year"),
                         sv.Number("down_nT_per_year")};
  return a;
}

CalibrationResource CalibrationResourceFromJson(const nlohmann::json& document) {
  const Doc d(document, "");
  CalibrationResource r;
  r.id = d.String("id");
  r.serial = d.String("serial");
  if (d.Has("version") && !d.At("version").is_null()) r.version = d.Integer("version");
  r.status = d.String("status");
  r.created_at = d.String("created_at");
  r.station_id = d.StringOr("station_id", "");
  r.method = d.String("method");
  const Doc f = d.Object("reference_field");
  r.reference_field = {f.String("source"),         f.Number("north_nT"),
                       f.Number("east_nT"),        f.Number("down_nT"),
                       f.Number("total_nT"),       f.Number("inclination_deg"),
                       f.Number("declination_deg")};
  const Doc p = d.Object("parameters");
  r.parameters.unit = p.String("unit");
  r.parameters.matrix = p.Mat("matrix");
  r.parameters.offset = p.Vec("offset");
  r.parameters.sensitivity = p.Vec("sensitivity");
  const Doc m = p.Object("misalignment");
  r.parameters.misalignment = {m.Number("a21"), m.Number("a31"), m.Number("a12")};
  if (p.Has("estimated_field")) {
    const Doc e = p.Object("estimated_field");
    r.parameters.estimated_field =
        EstimatedField{e.Number("inclination_deg"), e.Number("declination_deg")};
  }
  const Doc q = d.Object("quality");
  r.quality.passed = q.Bool("passed");
  const json& gates = q.At("gates");
  if (!gates.is_array()) Doc::Fail(q.Ptr("gates"), "must be an array");
  for (std::size_t i = 0; i < gates.size(); ++i) {
    const Doc g(gates[i], q.Ptr("gates") + "/" + std::to_string(i));
    r.quality.gates.push_back({g.String("name"), g.Bool("passed"), g.Number("value"),
                               g.Number("limit"), g.StringOr("reason", ""),
                               g.BoolOr("judged", true)});
  }
  if (q.Has("reasons")) {
    const json& reasons = q.At("reasons");
    if (!reasons.is_array()) Doc::Fail(q.Ptr("reasons"), "must be an array");
    for (std::size_t i = 0; i < reasons.size(); ++i) {
      if (!reasons[i].is_string()) {
        Doc::Fail(q.Ptr("reasons") + "/" + std::to_string(i), "must be a string");
      }
      r.quality.reasons.push_back(reasons[i].get<std::string>());
    }
  }
  r.quality.field_error_nT = BeforeAfterFrom(q.Object("field_error_nT"));
  if (q.Has("roll_error_deg"))
    r.quality.roll_error_deg = BeforeAfterFrom(q.Object("roll_error_deg"));
  r.quality.evaluated_on = q.String("evaluated_on");
  if (q.Has("evaluation_samples")) r.quality.evaluation_samples = q.Integer("evaluation_samples");
  if (q.Has("evaluation_outliers"))
    r.quality.evaluation_outliers = q.Integer("evaluation_outliers");
  if (q.Has("solver")) {
    const Doc s = q.Object("solver");
    r.quality.solver =
        SolverDoc{s.String("termination"), s.Integer("iterations"), s.Number("initial_cost"),
                  s.Number("final_cost"), s.Bool("converged")};
  }
  if (q.Has("noise_model")) {
    const Doc n = q.Object("noise_model");
    r.quality.noise_model = NoiseModelDoc{n.Number("sensor_noise"), n.Number("angle_sigma_deg"),
                                          n.String("angle_sigma_source")};
  }
  if (q.Has("parameter_std")) {
    const Doc s = q.Object("parameter_std");
    r.quality.parameter_std = ParameterStd{s.Mat("matrix"), s.Vec("offset")};
  }
  r.quality.samples_used = q.Integer("samples_used");
  r.quality.outliers_rejected = q.Integer("outliers_rejected");
  return r;
}

ParameterSet ParameterSetFromJson(const nlohmann::json& document) {
  const Doc d(document, "");
  ParameterSet s;
  s.serial = d.String("serial");
  s.version = d.Integer("version");
  s.calibration_id = d.String("calibration_id");
  s.created_at = d.String("created_at");
  s.unit = d.String("unit");
  s.matrix = d.Mat("matrix");
  s.offset = d.Vec("offset");
  s.compensation_matrix = d.Mat("compensation_matrix");
  s.digest = d.String("digest");
  return s;
}

FieldAnswer ParseFieldAnswer(std::string_view body) { return FieldAnswerFromJson(ParseBody(body)); }
CalibrationResource ParseCalibrationResource(std::string_view body) {
  return CalibrationResourceFromJson(ParseBody(body));
}
ParameterSet ParseParameterSet(std::string_view body) {
  return ParameterSetFromJson(ParseBody(body));
}

Problem ParseProblem(std::string_view body) {
  const json document = ParseBody(body);
  const Doc d(document, "");
  Problem p;
  p.type = d.StringOr("type", "about:blank");
  p.title = d.StringOr("title", "");
  p.status = static_cast<int>(d.Integer("status"));
  p.detail = d.StringOr("detail", "");
  p.instance = d.StringOr("instance", "");
  if (d.Has("errors")) {
    const json& errors = d.At("errors");
    if (!errors.is_array()) Doc::Fail("/errors", "must be an array");
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const Doc e(errors[i], "/errors/" + std::to_string(i));
      p.errors.push_back(
          {e.StringOr("pointer", ""), e.StringOr("parameter", ""), e.StringOr("message", "")});
    }
  }
  if (d.Has("errors_omitted"))
    p.errors_omitted = static_cast<std::size_t>(d.Integer("errors_omitted"));
  return p;
}

namespace {
template <typename T, typename F>
Page<T> ParsePage(std::string_view body, F from_json) {
  const json document = ParseBody(body);
  const Doc d(document, "");
  const json& items = d.At("items");
  if (!items.is_array()) Doc::Fail("/items", "must be an array");
  Page<T> page;
  for (std::size_t i = 0; i < items.size(); ++i) {
    try {
      page.items.push_back(from_json(items[i]));
    } catch (const ValidationError& e) {
      // Re-anchor the item's pointer under /items/i.
      auto errors = e.errors();
      for (auto& fe : errors) fe.pointer = "/items/" + std::to_string(i) + fe.pointer;
      throw ValidationError(std::move(errors), e.omitted());
    }
  }
  if (d.Has("next_page_token") && !d.At("next_page_token").is_null()) {
    page.next_page_token = d.String("next_page_token");
  }
  return page;
}
}  // namespace

Page<CalibrationResource> ParseCalibrationPage(std::string_view body) {
  return ParsePage<CalibrationResource>(body, CalibrationResourceFromJson);
}
Page<ParameterSet> ParseParameterPage(std::string_view body) {
  return ParsePage<ParameterSet>(body, ParameterSetFromJson);
}

}  // namespace magcal::wire
