// Operations routes: liveness, readiness, metrics, the OpenAPI document.

#include <nlohmann/json.hpp>

#include "call.h"
#include "magcal/common/version.h"
#include "magcal/store/store.h"

namespace magcal::api::detail {

// The release version and source revision are public here so that an operator (or a
// load balancer's probe log) can tell which build answers; they name no secret.
void HandleLivez(Call& call) {
  nlohmann::ordered_json body;
  body["status"] = "live";
  body["version"] = Version();
  body["revision"] = SourceRevision();
  SendJson(call.res, 200, body.dump());
}

void HandleReadyz(Call& call) {
  nlohmann::ordered_json body;
  bool ready = true;
  if (call.services.draining->load()) {
    ready = false;
    body["status"] = "draining";
  }
  const store::StoreHealth health = call.services.store->Health();
  body["database"] = {{"open", health.open},
                      {"migrated", health.migrated},
                      {"schema_version", health.schema_version}};
  if (!health.ready()) {
    ready = false;
    body["database"]["detail"] = health.detail;
    if (!body.contains("status")) body["status"] = "database not ready";
  }
  if (ready) body["status"] = "ready";
  SendJson(call.res, ready ? 200 : 503, body.dump());
  call.res.set_header("Cache-Control", "no-store");
}

void HandleMetrics(Call& call) {
  SendJson(call.res, 200, call.services.metrics->Render(),
           "text/plain; version=0.0.4; charset=utf-8");
  call.res.set_header("Cache-Control", "no-store");
}

void HandleOpenApi(Call& call) {
  SendJson(call.res, 200, HttpServer::OpenApiDocument());
  call.res.set_header("Cache-Control", "public, max-age=300");
}

}  // namespace magcal::api::detail
