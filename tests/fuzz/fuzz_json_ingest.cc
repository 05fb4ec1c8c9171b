// libFuzzer target: the JSON body of a calibration submission (wire::ParseCalibrationJson).
// Any input must end in a CalibrationRequest or a ValidationError/magcal::Error — never a
// crash, a sanitizer report, or an unbounded allocation (-rss_limit_mb in deploy/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "magcal/common/error.h"
#include "magcal/wire/calibration_request.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  try {
    (void)magcal::wire::ParseCalibrationJson(body);
  } catch (const magcal::Error&) {
  }
  return 0;
}
