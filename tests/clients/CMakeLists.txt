# Tests of the clients: the library's pieces, the CLI's error paths (no server
# needed), and black-box end-to-end runs of `magcal` against the real
# magcal-server on a free loopback port with a temporary database.
add_library(magcal_clients_test_harness STATIC harness.cc)
target_link_libraries(magcal_clients_test_harness PUBLIC PkgConfig::HTTPLIB PRIVATE magcal::options)

magcal_add_test(clients_library_test SOURCES library_test.cc
  LIBS magcal_clients_test_harness magcal::clients)

magcal_add_test(clients_cli_errors_test SOURCES cli_errors_test.cc
  LIBS magcal_clients_test_harness magcal::wire)
add_dependencies(clients_cli_errors_test magcal)
target_compile_definitions(clients_cli_errors_test PRIVATE MAGCAL_CLI_BIN="$<TARGET_FILE:magcal>")

# e2e_test.cc (simulate -> submit -> params -> apply against the real server,
# retry through a losing proxy, offline cache) does not compile yet against
# Debian's cpp-httplib 0.11.4 and is not registered; see the issue note.
