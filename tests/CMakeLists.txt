# Three tiers (STYLE.md): unit tests mirroring the source tree, black-box
# tests against the real server binary, and Google Benchmark programs.
include(GoogleTest)

# magcal_add_test(NAME SOURCES... [LIBS ...]): one GoogleTest executable, registered with CTest.
function(magcal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE magcal::options GTest::gtest_main GTest::gmock ${ARG_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "MAGCAL_GEOMAG_DIR=${MAGCAL_GEOMAG_BUILD_DIR}")
endfunction()

add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(api)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(repro)
if(MAGCAL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
option(MAGCAL_FUZZ "Build the libFuzzer targets (clang only; deploy/fuzz.sh)" OFF)
if(MAGCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
