# The one support library of the tests (namespace magcal::testing): temporary directories,
# child processes with bounded waits and captured output, the real magcal-server and magcal
# binaries, HTTP helpers on loopback. The binaries' paths are compiled in.
add_library(magcal_test_support STATIC
  src/temp_dir.cc src/process.cc src/http.cc src/server_process.cc src/losing_proxy.cc
  src/magcal_cli.cc)
target_include_directories(magcal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(magcal_test_support
  PUBLIC magcal::httplib GTest::gtest
  PRIVATE magcal::options Threads::Threads)
target_compile_definitions(magcal_test_support PRIVATE
  MAGCAL_SERVER_BINARY="$<TARGET_FILE:magcal-server>" MAGCAL_CLI_BINARY="$<TARGET_FILE:magcal>")
# Built after the binaries whose paths it holds, so a test never starts a missing one.
add_dependencies(magcal_test_support magcal-server magcal)
