// Client-side parsers of the API answers (resources.h): every member checked for
// presence and type, with the JSON pointer of the first one that is wrong.

#include <cmath>

#include "magcal/common/error.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/validation.h"

namespace magcal::wire {
namespace {

using nlohmann::json;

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
  /// 12 rows of 12 numbers (a parameter covariance).
  [[nodiscard]] ParameterCovariance Covariance(const char* name) const {
    const json& v = At(name);
    if (!v.is_array() || v.size() != 12) Fail(Ptr(name), "must be 12 rows of 12 numbers");
    ParameterCovariance out;
    for (std::size_t r = 0; r < 12; ++r) {
      const std::string rp = Ptr(name) + "/" + std::to_string(r);
      if (!v[r].is_array() || v[r].size() != 12) Fail(rp, "must be a row of 12 numbers");
      for (std::size_t c = 0; c < 12; ++c) {
        out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            NumberOf(v[r][c], rp + "/" + std::to_string(c));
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

/// `quality.noise_model` (docs/spec/api.md §3.5).
NoiseModelDoc NoiseModelOf(const Doc& n) {
  NoiseModelDoc m{n.Number("sensor_noise"), n.Number("angle_sigma_deg"),
                  n.String("angle_sigma_source"), std::nullopt};
  if (n.Has("angle_sigma_estimated_deg")) {
    m.angle_sigma_estimated_deg = n.Number("angle_sigma_estimated_deg");
  }
  return m;
}

StationStatusDoc StationStatusOf(const Doc& st) {
  return {st.String("status"), st.String("policy"), st.String("run_kind"), st.String("summary"),
          st.Bool("check_standard_overdue")};
}

TemperatureStats TemperatureOf(const Doc& t) {
  const std::int64_t samples = t.Integer("samples");
  if (samples < 1) Doc::Fail(t.Ptr("samples"), "must be a positive integer");
  return {t.Number("min_C"), t.Number("mean_C"), t.Number("max_C"),
          static_cast<std::size_t>(samples)};
}

}  // namespace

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
  auto entry = [&m](const char* name) -> std::optional<double> {
    if (m.At(name).is_null()) return std::nullopt;
    return m.Number(name);
  };
  r.parameters.misalignment = {entry("a21"), entry("a31"), entry("a12"), m.StringOr("reason", "")};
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
  if (q.Has("noise_model")) r.quality.noise_model = NoiseModelOf(q.Object("noise_model"));
  if (q.Has("parameter_std")) {
    const Doc s = q.Object("parameter_std");
    r.quality.parameter_std = ParameterStd{s.Mat("matrix"), s.Vec("offset")};
  }
  if (q.Has("parameter_covariance"))
    r.quality.parameter_covariance = q.Covariance("parameter_covariance");
  r.quality.samples_used = q.Integer("samples_used");
  r.quality.outliers_rejected = q.Integer("outliers_rejected");
  if (d.Has("station_status")) r.station_status = StationStatusOf(d.Object("station_status"));
  if (d.Has("temperature")) r.temperature = TemperatureOf(d.Object("temperature"));
  return r;
}

namespace {

/// `coefficients` or `std` of a thermal block: 12 rows of `width` numbers.
std::vector<std::vector<double>> Rows12(const Doc& d, const char* name, std::size_t width) {
  const json& v = d.At(name);
  const std::string shape = "must be 12 rows of " + std::to_string(width) + " numbers";
  if (!v.is_array() || v.size() != 12) Doc::Fail(d.Ptr(name), shape);
  std::vector<std::vector<double>> out(12);
  for (std::size_t r = 0; r < 12; ++r) {
    const std::string rp = d.Ptr(name) + "/" + std::to_string(r);
    if (!v[r].is_array() || v[r].size() != width) Doc::Fail(rp, shape);
    for (std::size_t k = 0; k < width; ++k) {
      out[r].push_back(Doc::NumberOf(v[r][k], rp + "/" + std::to_string(k)));
    }
  }
  return out;
}

}  // namespace

ThermalBlock ThermalBlockFromJson(const nlohmann::json& document, const std::string& pointer) {
  const Doc d(document, pointer);
  ThermalBlock b;
  b.t0_C = d.Number("t0_C");
  const json& range = d.At("range_C");
  if (!range.is_array() || range.size() != 2) {
    Doc::Fail(d.Ptr("range_C"), "must be [lowest, highest] in °C");
  }
  b.min_C = Doc::NumberOf(range[0], d.Ptr("range_C") + "/0");
  b.max_C = Doc::NumberOf(range[1], d.Ptr("range_C") + "/1");
  if (!(b.min_C <= b.max_C)) Doc::Fail(d.Ptr("range_C"), "must have its lowest first");
  const std::int64_t order = d.Integer("order");
  if (order != 1 && order != 2) Doc::Fail(d.Ptr("order"), "must be 1 or 2");
  b.order = static_cast<int>(order);
  b.coefficients = Rows12(d, "coefficients", static_cast<std::size_t>(b.order) + 1);
  b.std = Rows12(d, "std", static_cast<std::size_t>(b.order) + 1);
  return b;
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
  if (d.Has("temperature")) s.temperature = ThermalBlockFromJson(d.At("temperature"));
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
