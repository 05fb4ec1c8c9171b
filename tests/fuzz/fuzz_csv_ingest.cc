// libFuzzer target: the CSV body of a calibration submission with its query string
// (wire::ParseCalibrationCsv). The input is "<query>\n<csv body>": the first line is split
// into parameters the way the HTTP layer does (cpp-httplib's parse_query_text).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "magcal/common/error.h"
#include "magcal/wire/calibration_request.h"
// (keep this order)
#include <Eigen/Core>

#include "magcal/http/httplib.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const std::size_t nl = all.find('\n');
  const std::string query(all.substr(0, nl == std::string_view::npos ? all.size() : nl));
  const std::string_view body =
      nl == std::string_view::npos ? std::string_view{} : all.substr(nl + 1);
  httplib::Params params;
  httplib::detail::parse_query_text(query, params);
  magcal::wire::QueryParams q(params.begin(), params.end());
  try {
    (void)magcal::wire::ParseCalibrationCsv(body, q);
  } catch (const magcal::Error&) {
  }
  return 0;
}
