// The pages: GET /, GET /sensors/{serial}, GET /calibrations/{id} and their files
// under GET /assets/{name}. A page is a shell without data: its script reads
// everything from the API (/v1/...) with the browser session's key, so the pages
// show exactly what the key's role may read (docs/spec/api.md §1.3 "Auth and roles"), and data is
// never baked into HTML. Chart.js is served from the binary: no request leaves the server.

#include <string_view>

#include "call.h"
#include "magcal/common/error.h"
#include "magcal/wire/validation.h"
#include "web_assets.h"

namespace magcal::api::detail {
namespace {

const WebAsset* FindAsset(std::string_view name) {
  for (const WebAsset& a : WebAssets()) {
    if (name == a.name) return &a;
  }
  return nullptr;
}

/// Scripts and styles from this server only; no inline code, no other origin.
void SetPageHeaders(httplib::Response& res) {
  res.set_header("Content-Security-Policy",
                 "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
                 "connect-src 'self'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
}

void SendAsset(Call& call, std::string_view name, const char* cache_control) {
  const WebAsset* a = FindAsset(name);
  if (a == nullptr) {
    if (name == "chart.umd.js") {
      throw Error(ErrorKind::kNotFound,
                  "Chart.js was not installed when this server was built: run "
                  "deploy/install-deps.sh (npm ci in api/web), then rebuild.");
    }
    throw Error(ErrorKind::kNotFound, "There is no asset named '" + std::string(name) + "'.");
  }
  call.res.status = 200;
  call.res.set_content(reinterpret_cast<const char*>(a->data), a->size, a->content_type);
  call.res.set_header("Cache-Control", cache_control);
  SetPageHeaders(call.res);
}

}  // namespace

void HandleIndexPage(Call& call) { SendAsset(call, "index.html", "no-cache"); }

void HandleSensorPage(Call& call) {
  const std::string serial = call.PathParam(0);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  SendAsset(call, "sensor.html", "no-cache");
}

void HandleReportPage(Call& call) { SendAsset(call, "report.html", "no-cache"); }

void HandleStationPage(Call& call) { SendAsset(call, "station.html", "no-cache"); }

void HandleProductPage(Call& call) {
  const std::string serial = call.PathParam(0);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  SendAsset(call, "product.html", "no-cache");
}

void HandleAsset(Call& call) {
  const std::string name = call.PathParam(0);
  if (name.size() > 5 && name.compare(name.size() - 5, 5, ".html") == 0) {
    throw Error(ErrorKind::kNotFound, "There is no asset named '" + name + "'.");
  }
  SendAsset(call, name, "public, max-age=3600");
}

}  // namespace magcal::api::detail
