cmake_minimum_required(VERSION 3.25)
project(magcal VERSION 0.1.0 LANGUAGES CXX)

# magcal: calibration service for three-axis magnetometers.
# The module graph is written in target_link_libraries below the subdirectories
# (core/CMakeLists.txt has the graph of core's areas; docs/architecture.md all of it):
#   magcal_store (core)                  <- magcal_storage
#   magcal_service, magcal_store (core)  <- magcal_api <- magcal-server (storage meets HTTP)
#   magcal_wire  (wire schema)           <- magcal_api, magcal_clients

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MAGCAL_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(MAGCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MAGCAL_BUILD_TESTS "Build the test suite" ON)
option(MAGCAL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(MAGCAL_CCACHE "Compile through ccache when it is installed" ON)
# deploy/test.sh runs the plain and the sanitized tree in one CTest schedule; the
# sanitized tree's tests carry this prefix (asan:) so that every name says which it is.
set(MAGCAL_TEST_PREFIX "" CACHE STRING "Prefix of every CTest test name of this build tree")

# ccache: deploy/test.sh and the container build share one cache (CCACHE_BASEDIR
# makes the source paths relative), so that the image's server build can reuse
# the test build's objects (same flags); docs/operations.md §8 says how well.
if(MAGCAL_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(MAGCAL_CCACHE_PROGRAM ccache)
  if(MAGCAL_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${MAGCAL_CCACHE_PROGRAM})
  endif()
endif()

include(GNUInstallDirs)
include(cmake/MagcalWarnings.cmake)
include(cmake/MagcalUnity.cmake)
include(cmake/MagcalDependencies.cmake)
include(cmake/MagcalVersion.cmake)

add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(api)
add_subdirectory(server)
add_subdirectory(clients)

include(cmake/MagcalInstall.cmake)
include(cmake/MagcalPackaging.cmake)

if(MAGCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
