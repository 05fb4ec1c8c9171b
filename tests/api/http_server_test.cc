// HttpServer's construction: its required dependencies are checked once, there, so that no
// handler has to null-check them.

#include "magcal/api/http_server.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "magcal/geomag/field_model.h"

namespace magcal::api {
namespace {

TEST(HttpServerConstruction, RefusesAMissingStoreNamingTheOption) {
  const FieldModel field_model = FieldModel::LoadDefault();
  ServerOptions options;
  options.port = 0;
  try {
    HttpServer server(options, {&field_model, nullptr, {}});
    FAIL() << "constructed an HttpServer without a store";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ServiceDependencies::store"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace magcal::api
