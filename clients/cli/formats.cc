#include "formats.h"

#include <cctype>

#include "cli.h"

namespace magcal::cli {
namespace {

void AppendMatrix(std::string& out, const Eigen::Matrix3d& m) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out += std::string(",") + FormatShortest(m(i, j));
  }
}

std::string CMatrix(const Eigen::Matrix3d& m) {
  std::string out = "{";
  for (int i = 0; i < 3; ++i) {
    out += i == 0 ? "{" : ",\n    {";
    for (int j = 0; j < 3; ++j) out += (j == 0 ? "" : ", ") + FormatShortest(m(i, j));
    out += "}";
  }
  return out + "}";
}

/// A thermal set's block as C definitions (docs/spec/api.md §4.3); "" for any other set.
std::string CThermal(const wire::ParameterSet& set) {
  if (!set.temperature) return "";
  const wire::ThermalBlock& t = *set.temperature;
  const std::string width = std::to_string(t.order + 1);
  std::string out =
      "/* A thermal set: parameter i (m11 m12 m13 m21 m22 m23 m31 m32 m33 c1 c2 c3) at the sensor\n"
      " * temperature T is sum over k of MAGCAL_THERMAL_COEFFICIENTS[i][k] * (T - MAGCAL_T0_C)^k,\n"
      " * valid over [MAGCAL_TEMPERATURE_MIN_C, MAGCAL_TEMPERATURE_MAX_C] only (do not\n"
      " * extrapolate); MAGCAL_MATRIX and MAGCAL_OFFSET are its value at T0. */\n";
  out += "#define MAGCAL_THERMAL 1\n";
  out += "#define MAGCAL_T0_C " + FormatShortest(t.t0_C) + "\n";
  out += "#define MAGCAL_TEMPERATURE_MIN_C " + FormatShortest(t.min_C) + "\n";
  out += "#define MAGCAL_TEMPERATURE_MAX_C " + FormatShortest(t.max_C) + "\n";
  out += "#define MAGCAL_THERMAL_ORDER " + std::to_string(t.order) + "\n";
  out += "static const double MAGCAL_THERMAL_COEFFICIENTS[12][" + width + "] = {";
  for (std::size_t i = 0; i < t.coefficients.size(); ++i) {
    out += i == 0 ? "{" : ",\n    {";
    for (std::size_t k = 0; k < t.coefficients[i].size(); ++k) {
      out += (k == 0 ? "" : ", ") + FormatShortest(t.coefficients[i][k]);
    }
    out += "}";
  }
  return out + "};\n\n";
}

}  // namespace

void RefuseThermalInCsv(const wire::ParameterSet& set) {
  if (!set.temperature) return;
  BadInput(set.serial + " version " + std::to_string(set.version) +
           " is a thermal parameter set: a CSV row carries M and c only, not their temperature "
           "coefficients; use --format json (magcal apply --temperature-column) or c-header");
}

std::string ParametersCsvHeader() {
  return "serial,version,calibration_id,created_at,unit,m11,m12,m13,m21,m22,m23,m31,m32,m33,c1,"
         "c2,c3,k11,k12,k13,k21,k22,k23,k31,k32,k33,digest\n";
}

std::string ParametersCsvRow(const wire::ParameterSet& set) {
  std::string out = set.serial + "," + std::to_string(set.version) + "," + set.calibration_id +
                    "," + set.created_at + "," + set.unit;
  AppendMatrix(out, set.matrix);
  for (int i = 0; i < 3; ++i) out += "," + FormatShortest(set.offset(i));
  AppendMatrix(out, set.compensation_matrix);
  return out + "," + set.digest + "\n";
}

std::string ParametersCHeader(const wire::ParameterSet& set) {
  std::string guard = "MAGCAL_PARAMS_";
  for (const char ch : set.serial) {
    const auto c = static_cast<unsigned char>(ch);
    guard.push_back(std::isalnum(c) != 0 ? static_cast<char>(std::toupper(c)) : '_');
  }
  guard += "_V" + std::to_string(set.version) + "_H";
  std::string out;
  out += "/* magcal parameter set of sensor " + set.serial + ", version " +
         std::to_string(set.version) + ".\n";
  out += " * calibration " + set.calibration_id + ", created " + set.created_at + "\n";
  out += " * digest " + set.digest + "\n";
  out += " * Model: V = MAGCAL_MATRIX * B_body + MAGCAL_OFFSET (V in " + set.unit + ", B in nT).\n";
  out += " * Compensation: B_body[nT] = MAGCAL_COMPENSATION_MATRIX * (V - MAGCAL_OFFSET). */\n";
  out += "#ifndef " + guard + "\n#define " + guard + "\n\n";
  out += "#define MAGCAL_SERIAL \"" + set.serial + "\"\n";
  out += "#define MAGCAL_VERSION " + std::to_string(set.version) + "\n";
  out += "#define MAGCAL_UNIT \"" + set.unit + "\"\n";
  out += "#define MAGCAL_DIGEST \"" + set.digest + "\"\n\n";
  out += "/* output units per nT */\nstatic const double MAGCAL_MATRIX[3][3] = " +
         CMatrix(set.matrix) + ";\n";
  out += "/* output units */\nstatic const double MAGCAL_OFFSET[3] = {" +
         FormatShortest(set.offset(0)) + ", " + FormatShortest(set.offset(1)) + ", " +
         FormatShortest(set.offset(2)) + "};\n";
  out +=
      "/* nT per output unit: the inverse of MAGCAL_MATRIX */\n"
      "static const double MAGCAL_COMPENSATION_MATRIX[3][3] = " +
      CMatrix(set.compensation_matrix) + ";\n\n";
  out += CThermal(set);
  out += "#endif /* " + guard + " */\n";
  return out;
}

}  // namespace magcal::cli
