// The route table: every route the server registers, with who may call it.
// The OpenAPI document (openapi.cc) must describe exactly these (a test checks).

#include "call.h"

namespace magcal::api::detail {

const std::vector<Route>& RouteTable() {
  static const std::vector<Route> routes = {
      {"GET", "/livez", Permission::kPublic, HandleLivez},
      {"GET", "/readyz", Permission::kPublic, HandleReadyz},
      {"GET", "/metrics", Permission::kPublic, HandleMetrics},
      {"GET", "/v1/openapi.json", Permission::kPublic, HandleOpenApi},
      {"GET", "/v1/field", Permission::kRead, HandleField},
      {"POST", "/v1/sensors/{serial}/calibrations", Permission::kSubmit, HandleSubmitCalibration},
      {"GET", "/v1/sensors/{serial}/calibrations", Permission::kRead, HandleListCalibrations},
      {"POST", "/v1/sensors/{serial}/thermal-models", Permission::kSubmit, HandleFitThermalModel},
      {"POST", "/v1/sensors/{serial}/thermal-calibrations", Permission::kSubmit,
       HandleSubmitThermalCalibrations},
      {"GET", "/v1/thermal-models/{id}", Permission::kRead, HandleGetThermalModel},
      {"GET", "/v1/calibrations/{id}", Permission::kRead, HandleGetCalibration},
      {"GET", "/v1/calibrations/{id}/samples", Permission::kRead, HandleGetCalibrationSamples},
      {"GET", "/v1/calibrations/{id}/figures", Permission::kRead, HandleGetCalibrationFigures},
      {"GET", "/v1/calibrations/{id}/certificate.xml", Permission::kRead, HandleGetCertificate},
      {"GET", "/v1/sensors/{serial}/parameters", Permission::kRead, HandleGetParameters},
      {"GET", "/v1/parameters", Permission::kRead, HandleBulkParameters},
      {"GET", "/v1/sensors", Permission::kRead, HandleListSensors},
      {"GET", "/v1/signing-keys", Permission::kPublic, HandleSigningKeys},
      // Pages (shells without data: their scripts read the API with the session's key).
      {"GET", "/", Permission::kPublic, HandleIndexPage},
      {"GET", "/sensors/{serial}", Permission::kPublic, HandleSensorPage},
      {"GET", "/calibrations/{id}", Permission::kPublic, HandleReportPage},
      {"GET", "/stations/{id}", Permission::kPublic, HandleStationPage},
      {"GET", "/products/{product_serial}", Permission::kPublic, HandleProductPage},
      {"GET", "/assets/{name}", Permission::kPublic, HandleAsset},
      {"GET", "/v1/keys", Permission::kManageKeys, HandleListKeys},
      {"POST", "/v1/keys", Permission::kManageKeys, HandleCreateKey},
      {"DELETE", "/v1/keys/{id}", Permission::kManageKeys, HandleRevokeKey},
      // Measurement assurance (docs/spec/api.md §9, model.md §16).
      {"GET", "/v1/stations", Permission::kRead, HandleListStations},
      {"GET", "/v1/stations/{id}", Permission::kRead, HandleGetStation},
      {"GET", "/v1/stations/{id}/comparison", Permission::kRead, HandleCompareStations},
      {"POST", "/v1/stations/{id}/check-standards", Permission::kManageKeys,
       HandleAddCheckStandard},
      {"POST", "/v1/stations/{id}/actions", Permission::kManageKeys, HandleAddStationAction},
      {"POST", "/v1/stations/{id}/rebaseline", Permission::kManageKeys, HandleRebaselineStation},
      // Products: installations, effective sets and acceptance checks (docs/spec/api.md §11).
      {"POST", "/v1/products/{product_serial}/installations", Permission::kSubmit,
       HandleSubmitInstallation},
      {"GET", "/v1/products/{product_serial}/installations", Permission::kRead,
       HandleListInstallations},
      {"GET", "/v1/products/{product_serial}/installations/{version}", Permission::kRead,
       HandleGetInstallation},
      {"GET", "/v1/installations/{id}/samples", Permission::kRead, HandleGetInstallationSamples},
      {"GET", "/v1/products/{product_serial}/parameters", Permission::kRead,
       HandleGetProductParameters},
      {"POST", "/v1/sensors/{serial}/checks", Permission::kSubmit, HandleSubmitSensorCheck},
      {"GET", "/v1/sensors/{serial}/checks", Permission::kRead, HandleListSensorChecks},
      {"POST", "/v1/products/{product_serial}/checks", Permission::kSubmit,
       HandleSubmitProductCheck},
      {"GET", "/v1/products/{product_serial}/checks", Permission::kRead, HandleListProductChecks},
      {"GET", "/v1/checks/{id}/samples", Permission::kRead, HandleGetCheckSamples},
  };
  return routes;
}

}  // namespace magcal::api::detail
