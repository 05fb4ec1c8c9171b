// libFuzzer target: the JSON fast path (api/wire/src/request_json_fast.h) against nlohmann's
// parser alone. For every input both must end in the same request or the same errors,
// message for message; any difference is a crash (the fast path promises to accept only
// what nlohmann accepts, with the same events).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "magcal/common/error.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/validation.h"
#include "request_internal.h"

namespace {
std::string Outcome(std::string_view body, magcal::wire::internal::JsonParser parser) {
  try {
    return "ok " + magcal::wire::RenderCalibrationJson(
                       magcal::wire::internal::ParseCalibrationJson(body, parser));
  } catch (const magcal::wire::ValidationError& e) {
    std::string out = "invalid " + std::to_string(e.omitted());
    for (const auto& fe : e.errors()) {
      out += '\n' + fe.pointer + '\t' + fe.message + '\t' + fe.parameter +
             (fe.malformed ? "\t400" : "\t422");
    }
    return out;
  } catch (const magcal::Error& e) {
    return std::string("error ") + e.what();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  if (Outcome(body, magcal::wire::internal::JsonParser::kAuto) !=
      Outcome(body, magcal::wire::internal::JsonParser::kNlohmann)) {
    std::abort();
  }
  return 0;
}
