// libFuzzer target: the query-string checks of the HTTP layer (api/src/query.cc) on what
// cpp-httplib parses from a request target: known/repeated parameters, numbers, integers.
#include <cstddef>
#include <cstdint>
#include <string>

#include "../../api/src/query.h"
#include "magcal/common/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  httplib::Request req;
  httplib::detail::parse_query_text(text, req.params);
  using magcal::api::detail::Parameter;
  try {
    magcal::api::detail::RequireKnownParameters(
        req, {"latitude_deg", "longitude_deg", "altitude_m", "date", "model", "limit"});
  } catch (const magcal::Error&) {
  }
  for (const char* name : {"latitude_deg", "longitude_deg", "altitude_m"}) {
    if (auto v = Parameter(req, name)) {
      try {
        (void)magcal::api::detail::ParseNumberParameter(name, *v, "deg");
      } catch (const magcal::Error&) {
      }
    }
  }
  if (auto v = Parameter(req, "limit")) {
    try {
      (void)magcal::api::detail::ParseIntegerParameter("limit", *v, 1, 1000);
    } catch (const magcal::Error&) {
    }
  }
  return 0;
}
