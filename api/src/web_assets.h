#pragma once
// The files of the report pages (api/web/src) and Chart.js, compiled into the
// server by api/web/embed.cmake (generated web_assets.cc).

#include <cstddef>
#include <vector>

namespace magcal::api::detail {

struct WebAsset {
  const char* name;          ///< file name, e.g. "report.js"
  const char* content_type;  ///< media type with charset
  const unsigned char* data;
  std::size_t size;
};

/// Every embedded file.
const std::vector<WebAsset>& WebAssets();

}  // namespace magcal::api::detail
