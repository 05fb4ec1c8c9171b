add_subdirectory(http)
add_subdirectory(wire)
# magcal_wire: the JSON wire schema shared with clients.
# magcal_api: HTTP handlers over the core (no concrete storage here).

# The OpenAPI document lives in api/openapi/openapi.json and is compiled into the library.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/openapi/openapi.json MAGCAL_OPENAPI_JSON)
configure_file(openapi/openapi_document.cc.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS openapi/openapi.json)

add_library(magcal_api
  src/problem.cc
  src/metrics.cc
  src/http_server.cc
  src/request_guard.cc
  src/server_options.cc
  src/routes.cc
  src/query.cc
  src/log_writer.cc
  src/request_state.cc
  src/read_cache.cc
  src/ops_handlers.cc
  src/field_handler.cc
  src/body.cc
  src/inflate.cc
  src/connection.cc
  src/guarded_server.cc
  src/calibration_handlers.cc
  src/parameter_handlers.cc
  src/key_handlers.cc
  src/signing_keys.cc
  src/station_book.cc
  src/station_submit.cc
  src/station_handlers.cc
  src/thermal_handlers.cc
  src/thermal_calibrations.cc
  src/figures.cc
  src/figures_handler.cc
  src/certificate.cc
  src/certificate_handler.cc
  src/product_support.cc
  src/installation_handlers.cc
  src/product_parameters.cc
  src/check_handlers.cc
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cc)
add_library(magcal::api ALIAS magcal_api)
set_source_files_properties(src/figures.cc PROPERTIES
  COMPILE_DEFINITIONS "MAGCAL_VERSION=\"${PROJECT_VERSION}\"")
target_include_directories(magcal_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
magcal_unity(magcal_api)
target_link_libraries(magcal_api
  PUBLIC magcal::service magcal::assure magcal::store magcal::calib magcal::wire magcal::httplib
  PRIVATE magcal::options magcal::version nlohmann_json::nlohmann_json Threads::Threads
          prometheus-cpp::core PkgConfig::LIBDEFLATE LibXml2::LibXml2)
include(${CMAKE_CURRENT_SOURCE_DIR}/web/web.cmake)
