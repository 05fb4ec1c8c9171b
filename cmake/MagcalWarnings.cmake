# Compiler warnings and sanitizers, applied to magcal's own targets through
# the interface target magcal::options (never to third-party code).
add_library(magcal_options INTERFACE)
add_library(magcal::options ALIAS magcal_options)
target_compile_options(magcal_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wnull-dereference
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(MAGCAL_WERROR)
  target_compile_options(magcal_options INTERFACE -Werror)
endif()
if(MAGCAL_SANITIZE)
  target_compile_options(magcal_options INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(magcal_options INTERFACE -fsanitize=address,undefined)
  # GCC 12's -Wmaybe-uninitialized misfires on sanitizer-instrumented code (seen
  # here in libstdc++'s own <regex> at -O1 -fsanitize=address,undefined). The
  # plain -Werror build keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(magcal_options INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()
# Debug information of RelWithDebInfo builds (CMake's default flags there are -O2 -g): line
# tables only (-g1) unless asked otherwise. That is enough for backtraces, sanitizer reports and
# perf, and costs 30-45 % less compile CPU than -g (docs/operations.md §10); the packages and the
# image are stripped anyway. -DMAGCAL_DEBUG_LEVEL=2 gives gdb its variables back.
set(MAGCAL_DEBUG_LEVEL 1 CACHE STRING "-g level of magcal's own code in RelWithDebInfo builds")
set_property(CACHE MAGCAL_DEBUG_LEVEL PROPERTY STRINGS 0 1 2 3)
target_compile_options(magcal_options INTERFACE $<$<CONFIG:RelWithDebInfo>:-g${MAGCAL_DEBUG_LEVEL}>)
if(CMAKE_BUILD_TYPE STREQUAL "Debug" OR MAGCAL_SANITIZE)
  # basalt-headers habit: uninitialised Eigen matrices show up as NaN in checking builds.
  target_compile_definitions(magcal_options INTERFACE EIGEN_INITIALIZE_MATRICES_BY_NAN)
endif()

# Linker: LLVM's lld when installed (this kind of machine ships it): it links the ~45 test
# programs in about half the CPU time of GNU ld (docs/operations.md §9); else the default.
option(MAGCAL_LLD "Link with lld when it is installed" ON)
if(MAGCAL_LLD)
  find_program(MAGCAL_LLD_PROGRAM ld.lld)
  if(MAGCAL_LLD_PROGRAM)
    target_link_options(magcal_options INTERFACE -fuse-ld=lld)
  endif()
endif()
