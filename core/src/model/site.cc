#include "magcal/model/site.h"

namespace magcal {

std::string_view ToString(YawZero yaw_zero) {
  return yaw_zero == YawZero::kMagneticNorth ? "magnetic_north" : "geographic_north";
}

std::optional<YawZero> ParseYawZero(std::string_view text) {
  if (text == "magnetic_north") return YawZero::kMagneticNorth;
  if (text == "geographic_north") return YawZero::kGeographicNorth;
  return std::nullopt;
}

}  // namespace magcal
