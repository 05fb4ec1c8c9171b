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
  src/options.cc
  src/trust.cc)
add_library(magcal::clients ALIAS magcal_clients)
target_include_directories(magcal_clients PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(magcal_clients
  PUBLIC magcal::wire magcal::calib
  PRIVATE magcal::options magcal::httplib)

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
  cli/cmd_sync.cc
  cli/cmd_report.cc
  cli/cmd_check.cc)
target_link_libraries(magcal PRIVATE magcal::clients magcal::sim magcal::geomag magcal::version CLI11::CLI11
                                     magcal::options)
# --as-needed: the CLI uses core's simulator and field model but no estimator, so it
# needs GeographicLib and not Ceres (the magcal-client package then does not depend on it).
target_link_options(magcal PRIVATE LINKER:--as-needed)
magcal_unity(magcal_clients)
magcal_unity(magcal)
# GCC 12 reports a false -Wnull-dereference inside CLI11 2.1.2's CLI::detail::split
# (libstdc++ vector relocation inlined into App::parse); the code is third-party.
set_source_files_properties(cli/main.cc PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)

# libmagcal-client: the client library as the people who use it install it, shared
# (libmagcal-client.so.SOVERSION) and static (libmagcal-client.a). It is made of the objects
# of the libraries magcal_clients links, each compiled once, position independent, with its
# own include path (so the layering holds here as everywhere): the client sources, the wire
# schema, and the core areas common, model, geomag_inputs, estimate_options and calib. It so
# links only Eigen (headers), nlohmann-json (headers), cpp-httplib, libcrypto and zlib: never
# Ceres or GeographicLib, which only the server-side estimators and the field model need.
# The shared library links with --no-undefined, so a dependency that this list misses fails
# the build here instead of a consumer's link.
set(MAGCAL_CLIENT_LIBRARY_PARTS
  magcal_clients magcal_wire magcal_calib magcal_estimate_options magcal_model
  magcal_geomag_inputs magcal_common)
set_target_properties(${MAGCAL_CLIENT_LIBRARY_PARTS} PROPERTIES POSITION_INDEPENDENT_CODE ON)
set(_client_objects $<TARGET_OBJECTS:magcal_version>)
set(_client_core_includes "")
foreach(part IN LISTS MAGCAL_CLIENT_LIBRARY_PARTS)
  list(APPEND _client_objects $<TARGET_OBJECTS:${part}>)
  if(NOT part MATCHES "^magcal_(clients|wire)$")
    list(APPEND _client_core_includes ${CMAKE_BINARY_DIR}/core-include/${part})
  endif()
endforeach()

if(PROJECT_VERSION_MAJOR EQUAL 0)
  # 0.MINOR may break what 0.(MINOR-1) offered (CHANGELOG.md), so it names the ABI.
  set(MAGCAL_CLIENT_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
else()
  set(MAGCAL_CLIENT_SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
set(MAGCAL_CLIENT_SOVERSION ${MAGCAL_CLIENT_SOVERSION} PARENT_SCOPE)
foreach(kind shared static)
  string(TOUPPER ${kind} _kind)
  add_library(magcal_client_${kind} ${_kind} ${_client_objects})
  add_library(magcal::client_${kind} ALIAS magcal_client_${kind})
  set_target_properties(magcal_client_${kind} PROPERTIES
    OUTPUT_NAME magcal-client EXPORT_NAME client_${kind})
  # In the build tree the headers of its parts, as each part publishes them.
  target_include_directories(magcal_client_${kind} INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/api/wire/include>
    "$<BUILD_INTERFACE:${_client_core_includes}>"
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(magcal_client_${kind} INTERFACE cxx_std_20)
  target_link_libraries(magcal_client_${kind}
    PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
    PRIVATE PkgConfig::HTTPLIB OpenSSL::Crypto ZLIB::ZLIB)
endforeach()
set_target_properties(magcal_client_shared PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${MAGCAL_CLIENT_SOVERSION} EXPORT_NAME client)
# magcal::options for its link options (the sanitizers of the ASan build); the static
# library is not linked, so it needs none (and its export must not name the target).
target_link_libraries(magcal_client_shared PRIVATE magcal::options)
target_link_options(magcal_client_shared PRIVATE LINKER:--no-undefined LINKER:--as-needed)
