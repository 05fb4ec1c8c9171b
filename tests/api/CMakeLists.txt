# tests of api
add_subdirectory(wire)
magcal_add_test(magcal_api_openapi_routes_test
  SOURCES openapi_routes_test.cc
  LIBS magcal::api magcal::wire nlohmann_json::nlohmann_json)
magcal_add_test(magcal_api_http_server_test
  SOURCES http_server_test.cc
  LIBS magcal::api magcal::core)
magcal_add_test(magcal_api_problem_test
  SOURCES problem_test.cc
  LIBS magcal::api magcal::wire nlohmann_json::nlohmann_json)
