#pragma once
// What a route handler sees: the request, the response, the services, and the
// per-request state the middleware keeps for the access log. Handlers are
// small adapters: parse (wire), call a pure function (core), render (wire).

#include <atomic>
#include <chrono>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/api/http_server.h"
#include "magcal/common/samples.h"
#include "magcal/http/httplib.h"
#include "magcal/store/records.h"
#include "magcal/wire/validation.h"
#include "metrics.h"
#include "read_cache.h"

namespace magcal::api::detail {

/// Who may call a route (docs/spec/api.md §1.3 "Auth and roles").
enum class Permission {
  kPublic,      ///< no key needed (probes, metrics, the OpenAPI document)
  kRead,        ///< station, reader or admin
  kSubmit,      ///< station
  kManageKeys,  ///< admin
};

/// Per-request state, kept thread-locally by the middleware (cpp-httplib runs
/// pre-routing, the handler, the response write and the logger of one request
/// on the same worker thread).
struct RequestState {
  const void* request = nullptr;  ///< identity of the httplib::Request this belongs to
  std::chrono::steady_clock::time_point start;
  std::string id;
  std::string route = "unmatched";
  std::string serial;
  std::string key_id;
  std::string key_station;     ///< the station the caller's key is bound to ("" for none)
  std::string internal_error;  ///< text of a 5xx failure, for the log only
  std::size_t body_bytes = 0;  ///< request body bytes as received (after inflating gzip)
  /// Where a submission's time went, for its log line: (step, milliseconds) in order.
  std::vector<std::pair<const char*, double>> steps;
  /// Records the time since the previous step (or the request's start) as `step`.
  void Step(const char* step) {
    const auto now = std::chrono::steady_clock::now();
    steps.emplace_back(step, std::chrono::duration<double, std::milli>(now - last_step).count());
    last_step = now;
  }
  std::chrono::steady_clock::time_point last_step;
};

/// The state of `req` (fresh if the thread's state belonged to another request).
RequestState& StateOf(const httplib::Request& req);
/// Ends the state of the thread's current request (called after its log line).
void EndState();
/// The id of the request this thread is answering ("" between requests).
const std::string& CurrentRequestId();
/// Routes the solver's own messages (magcal/estimate/solver_log.h) to `log` as JSON lines
/// with the current request's id.
void RouteSolverLogTo(std::function<void(std::string_view line)> log);

/// Shared by every handler; owned by HttpServer.
struct Services {
  const ServerOptions* options = nullptr;
  const FieldModel* field_model = nullptr;
  store::Store* store = nullptr;  ///< never null: HttpServer's constructor refuses none
  Metrics* metrics = nullptr;
  std::atomic<bool>* draining = nullptr;
  ReadCache* cache = nullptr;
  const SigningKeys* signing_keys = nullptr;  ///< null: nothing is signed
};

struct Call {
  const httplib::Request& req;
  httplib::Response& res;
  const httplib::ContentReader* content;  ///< set for routes that read a body
  Services& services;
  RequestState& state;
  bool body_consumed = false;
  /// SHA-256 of the body ReadBody returned, if it was hashed as it arrived (body.h).
  std::optional<std::string> body_sha256{};

  /// The i-th path parameter ({serial}, {id}, …), in template order.
  [[nodiscard]] std::string PathParam(std::size_t i) const { return req.matches[i + 1].str(); }
};

using RouteHandler = void (*)(Call&);

struct Route {
  const char* method;  ///< "GET", "POST", "DELETE"
  const char* path;    ///< OpenAPI template
  Permission permission;
  RouteHandler handler;
};

/// Every route, in registration order.
const std::vector<Route>& RouteTable();

/// The body of a small JSON route as an object (415 unless application/json; 400 when it
/// is not a JSON object, the sentence showing `shape`). station_handlers.cc.
nlohmann::json JsonBody(Call& call, const char* shape);
/// Reports every member of `doc` not in `known` at its pointer (400).
void RefuseUnknown(const nlohmann::json& doc, std::initializer_list<const char*> known,
                   wire::ErrorCollector& errors);

/// Sends `body` (already JSON) with `status`.
void SendJson(httplib::Response& res, int status, std::string body,
              std::string_view content_type = "application/json");

/// Times a store call for the database metric.
template <typename F>
auto TimedStore(Services& services, std::string_view operation, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  struct Done {
    Services& s;
    std::string_view op;
    std::chrono::steady_clock::time_point t0;
    ~Done() {
      s.metrics->ObserveDatabase(
          op, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  } done{services, operation, t0};
  return f();
}

// Handlers (one file per resource).
void HandleLivez(Call& call);
void HandleReadyz(Call& call);
void HandleMetrics(Call& call);
void HandleOpenApi(Call& call);
void HandleField(Call& call);
void HandleSubmitCalibration(Call& call);
void HandleGetCalibration(Call& call);
void HandleGetCalibrationSamples(Call& call);
void HandleGetCalibrationFigures(Call& call);  // figures.cc
void HandleGetCertificate(Call& call);         // certificate_handler.cc
/// The stored calibration `id` (its serial noted for the log); a 404 problem when there is none.
std::optional<store::CalibrationRecord> FindCalibrationOr404(Call& call, const std::string& id);

/// `?page_size=&page_token=` of a list route (only those two parameters; 400 otherwise).
store::PageRequest PageRequestOf(const httplib::Request& req);  // parameter_handlers.cc
/// Computes the figures of a just-stored calibration in the background (figures.cc).
void WarmFigures(const store::CalibrationRecord& record, SampleTable table);
void HandleIndexPage(Call& call);  // page_handlers.cc
void HandleSensorPage(Call& call);
void HandleReportPage(Call& call);
void HandleAsset(Call& call);
void HandleListCalibrations(Call& call);
void HandleGetParameters(Call& call);
void HandleBulkParameters(Call& call);
void HandleListSensors(Call& call);  // parameter_handlers.cc
void HandleSigningKeys(Call& call);  // parameter_handlers.cc
void HandleListKeys(Call& call);
void HandleCreateKey(Call& call);
void HandleRevokeKey(Call& call);
void HandleListStations(Call& call);  // station_handlers.cc
void HandleGetStation(Call& call);
void HandleAddCheckStandard(Call& call);
void HandleAddStationAction(Call& call);
void HandleRebaselineStation(Call& call);
void HandleCompareStations(Call& call);
void HandleFitThermalModel(Call& call);            // thermal_handlers.cc
void HandleSubmitThermalCalibrations(Call& call);  // thermal_calibrations.cc
void HandleGetThermalModel(Call& call);            // thermal_handlers.cc
void HandleStationPage(Call& call);                // page_handlers.cc
void HandleProductPage(Call& call);                // page_handlers.cc
// Products (docs/spec/api.md §11).
void HandleSubmitInstallation(Call& call);  // installation_handlers.cc
void HandleListInstallations(Call& call);
void HandleGetInstallation(Call& call);
void HandleGetInstallationSamples(Call& call);
void HandleGetProductParameters(Call& call);  // product_parameters.cc
void HandleSubmitSensorCheck(Call& call);     // check_handlers.cc
void HandleSubmitProductCheck(Call& call);
void HandleListSensorChecks(Call& call);
void HandleListProductChecks(Call& call);
void HandleGetCheckSamples(Call& call);

}  // namespace magcal::api::detail
