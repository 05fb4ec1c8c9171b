# magcal-server: config, wiring of concrete storage to the HTTP layer.
add_library(magcal_server_cli STATIC src/huge_pages.cc src/listen_address.cc
  src/server_commands.cc)
magcal_unity(magcal_server_cli)
target_include_directories(magcal_server_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(magcal_server_cli
  PUBLIC magcal::api CLI11::CLI11
  PRIVATE magcal::options)

add_executable(magcal-server src/main.cc)
target_link_libraries(magcal-server PRIVATE magcal::options magcal_server_cli magcal::api
  magcal::storage magcal::version nlohmann_json::nlohmann_json Threads::Threads)
