#include "magcal/estimate/calibration_options.h"

#include <cmath>
#include <utility>

#include "magcal/common/error.h"
#include "magcal/common/number_format.h"

namespace magcal {
namespace {

/// Every method with its wire name (API.md `method`), in the order sentences list them.
constexpr std::array<std::pair<Method, std::string_view>, 5> kMethodNames = {{
    {Method::kAuto, "auto"},
    {Method::kPaper, "paper"},
    {Method::kLinear, "linear"},
    {Method::kRobust, "robust"},
    {Method::kEllipsoid, "ellipsoid"},
}};

/// "a, b, c or d".
template <typename Range, typename Name>
std::string InWords(const Range& range, Name name) {
  std::string out;
  for (std::size_t i = 0; i < range.size(); ++i) {
    if (i > 0) out += i + 1 == range.size() ? " or " : ", ";
    out += name(range[i]);
  }
  return out;
}

}  // namespace

std::string_view ToString(Method method) {
  for (const auto& [m, name] : kMethodNames) {
    if (m == method) return name;
  }
  return "auto";
}

std::optional<Method> ParseMethod(std::string_view text) {
  for (const auto& [m, name] : kMethodNames) {
    if (name == text) return m;
  }
  return std::nullopt;
}

Method ResolveMethod(Method requested, bool attitudes_known) {
  if (requested != Method::kAuto) return requested;
  return attitudes_known ? Method::kRobust : Method::kEllipsoid;
}

std::string MethodNamesInWords() {
  return InWords(kMethodNames, [](const auto& entry) { return std::string(entry.second); });
}

std::string GateNamesInWords() {
  return InWords(kGateSpecs, [](const GateSpec& gate) { return std::string(gate.name); });
}

const GateSpec* FindGate(std::string_view name) {
  for (const GateSpec& gate : kGateSpecs) {
    if (gate.name == name) return &gate;
  }
  return nullptr;
}

bool GateLimits::IsValid(std::string* why) const {
  for (const GateSpec& gate : kGateSpecs) {
    const double value = this->*gate.limit;
    if (std::isfinite(value) && value >= gate.lo && value <= gate.hi) continue;
    if (why != nullptr) {
      const std::string range = gate.hi >= 1e9 ? std::string("a number of 0 or more")
                                               : "a number from " + FormatSignificant(gate.lo, 6) +
                                                     " to " + FormatSignificant(gate.hi, 6);
      *why = "The limit of the \"" + std::string(gate.name) + "\" gate must be " +
             std::string(gate.what) + ", " + range + "; got " + FormatSignificant(value, 6) + ".";
    }
    return false;
  }
  return true;
}

GateLimits ApplyGateOverrides(GateLimits limits, const std::map<std::string, double>& overrides) {
  for (const auto& [name, value] : overrides) {
    const GateSpec* gate = FindGate(name);
    if (gate == nullptr) {
      throw Error(ErrorKind::kUnprocessable, "unknown quality gate '" + name + "'",
                  "/gates/" + name);
    }
    limits.*gate->limit = value;
  }
  std::string why;
  if (!limits.IsValid(&why)) throw Error(ErrorKind::kUnprocessable, why, "/gates");
  return limits;
}

}  // namespace magcal
