// The OpenAPI document served at /v1/openapi.json describes exactly the routes
// the server registers (the error mapping has its own tests: problem_test.cc).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "magcal/api/http_server.h"

namespace magcal::api {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

TEST(OpenApiDocument, IsOpenApi31) {
  const auto doc = nlohmann::json::parse(HttpServer::OpenApiDocument());
  EXPECT_EQ(doc["openapi"], "3.1.0");
  EXPECT_TRUE(doc["components"]["schemas"].contains("Problem"));
}

TEST(OpenApiDocument, DescribesExactlyTheRegisteredRoutes) {
  const auto doc = nlohmann::json::parse(HttpServer::OpenApiDocument());
  std::set<std::pair<std::string, std::string>> documented;
  for (const auto& [path, item] : doc["paths"].items()) {
    for (const auto& [method, op] : item.items()) documented.insert({path, method});
  }
  std::set<std::pair<std::string, std::string>> registered;
  for (const RouteInfo& r : HttpServer::Routes()) registered.insert({r.path, Lower(r.method)});
  EXPECT_EQ(documented, registered);
  EXPECT_GE(registered.size(), 14u);
}

TEST(OpenApiDocument, EveryReferenceResolves) {
  const auto doc = nlohmann::json::parse(HttpServer::OpenApiDocument());
  std::vector<std::string> refs;
  std::function<void(const nlohmann::json&)> walk = [&](const nlohmann::json& j) {
    if (j.is_object()) {
      for (const auto& [k, v] : j.items()) {
        if (k == "$ref") refs.push_back(v.get<std::string>());
        walk(v);
      }
    } else if (j.is_array()) {
      for (const auto& v : j) walk(v);
    }
  };
  walk(doc);
  ASSERT_FALSE(refs.empty());
  for (const std::string& r : refs) {
    ASSERT_EQ(r.rfind("#/", 0), 0u) << r;
    EXPECT_TRUE(doc.contains(nlohmann::json::json_pointer(r.substr(1)))) << r;
  }
}

// A rejected calibration has no parameter-set version: the schema allows null (OpenAPI 3.1
// writes "nullable" as a type list) and says so.
TEST(OpenApiDocument, ACalibrationsVersionIsNullableForARejectedOne) {
  const auto doc = nlohmann::json::parse(HttpServer::OpenApiDocument());
  const auto& version =
      doc["components"]["schemas"]["CalibrationResource"]["properties"]["version"];
  EXPECT_EQ(version["type"], nlohmann::json::array({"integer", "null"}));
  EXPECT_NE(version["description"].get<std::string>().find("null for a rejected"),
            std::string::npos)
      << version["description"];
}

}  // namespace
}  // namespace magcal::api
