# magcal_clients: the client library of calibration and production stations
# (submit, parameters with an ETag-revalidated on-disk cache, digest
# verification, compensation), and the `magcal` command-line tool on top of it.
# Clients share only the wire schema and the core with the server side; they
# never link storage or the server library.
add_library(magcal_clients
  src/cache.cc
  src/client.cc
  src/compensator.cc
  src/http_transport.cc
  src/options.cc)
add_library(magcal::clients ALIAS magcal_clients)
target_include_directories(magcal_clients PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(magcal_clients
  PUBLIC magcal::wire magcal::core
  PRIVATE magcal::options PkgConfig::HTTPLIB)

# The `magcal` command-line tool: a thin main over one file per subcommand.
add_executable(magcal
  cli/main.cc
  cli/cli.cc
  cli/formats.cc
  cli/cmd_apply.cc
  cli/cmd_field.cc
  cli/cmd_params.cc
  cli/cmd_simulate.cc
  cli/cmd_submit.cc
  cli/cmd_sync.cc)
target_link_libraries(magcal PRIVATE magcal::clients magcal::version CLI11::CLI11 magcal::options)
# GCC 12 reports a false -Wnull-dereference inside CLI11 2.1.2's CLI::detail::split
# (libstdc++ vector relocation inlined into App::parse); the code is third-party.
set_source_files_properties(cli/main.cc PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
