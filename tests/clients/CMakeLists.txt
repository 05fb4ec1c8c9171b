# Tests of the clients: the library's pieces, the CLI's error paths (no server
# needed), and black-box end-to-end runs of `magcal` against the real
# magcal-server on a free loopback port with a temporary database; magcal_test_support
# (tests/support/) runs both binaries.

magcal_add_test(clients_library_test SOURCES library_test.cc
  LIBS magcal_test_support magcal::clients magcal::sim)

magcal_add_test(clients_cli_errors_test SOURCES cli_errors_test.cc
  LIBS magcal_test_support magcal::wire)

# Thermal parameter sets: Compensator::Apply(v, temperature_C) and magcal apply --temperature-column.
magcal_add_test(clients_thermal_apply_test SOURCES thermal_apply_test.cc
  LIBS magcal_test_support magcal::clients magcal::wire)

if(TARGET magcal-server)
  magcal_add_test(clients_e2e_test SOURCES e2e_test.cc
    LIBS magcal_test_support magcal::clients magcal::wire)
  # Signed parameter sets (docs/spec/api.md §6.4): served, cached, exported, synced, rotated.
  magcal_add_test(clients_signature_test SOURCES signature_test.cc
    LIBS magcal_test_support magcal::clients magcal::wire nlohmann_json::nlohmann_json)
  # Products (docs/spec/api.md §11): params/apply/sync --product and check, against the server.
  magcal_add_test(clients_products_e2e_test SOURCES products_e2e_test.cc
    LIBS magcal_test_support magcal::clients magcal::wire magcal::sim nlohmann_json::nlohmann_json)
  target_include_directories(clients_products_e2e_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/server)
endif()

# `magcal --version`: the release version and the revision, one line, nothing else.
string(REPLACE "." "\\." _magcal_version_re "${PROJECT_VERSION}")
add_test(NAME ${MAGCAL_TEST_PREFIX}clients_cli_version COMMAND magcal --version)
set_tests_properties(${MAGCAL_TEST_PREFIX}clients_cli_version PROPERTIES
  PASS_REGULAR_EXPRESSION "^magcal ${_magcal_version_re} \\(revision [A-Za-z0-9._+~-]+\\)\n$")

# The installed client library (components client and dev): headers self-contained and
# free of Ceres/GeographicLib, the .so without them, .pc and CMake package in place.
add_test(NAME ${MAGCAL_TEST_PREFIX}clients_installed_library
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/installed_library_check.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CXX_COMPILER})
# Installs and compiles two consumers: among the slowest, so it starts early (tests/CMakeLists.txt).
set_tests_properties(${MAGCAL_TEST_PREFIX}clients_installed_library PROPERTIES COST 60)
