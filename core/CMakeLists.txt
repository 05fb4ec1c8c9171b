# core: the mathematics and domain of magcal. It knows no HTTP, JSON or SQL.
#
# One static library per area, with the layering written here as link edges
# (docs/architecture.md draws the same graph and tests/architecture_check.sh
# compares the two):
#
#   magcal_common
#   magcal_model            -> common
#   magcal_geomag_inputs    -> common          (model names, site dates: no GeographicLib)
#   magcal_geomag           -> geomag_inputs   (FieldModel on GeographicLib)
#   magcal_sim              -> model
#   magcal_calib            -> model
#   magcal_estimate_options -> model           (methods, gate limits and their table: no Ceres)
#   magcal_estimate         -> calib, estimate_options (Ceres)
#   magcal_store            -> model           (the storage interface; storage/ implements it)
#   magcal_service          -> estimate, geomag
#
# A wrong include fails the build: every area publishes only its own header
# folder (magcal/<area>/, staged below the build tree), so a file sees the headers
# of the areas its target links and no others.
#
# magcal_core links every area: for tests, benchmarks and reproduction programs,
# never for a product target (those name the areas they use).
set(MAGCAL_CORE_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# magcal_core_area(<target> AREA <folder> SOURCES <files…> [AREAS <targets…>]
#                  [PUBLIC <libs…>] [PRIVATE <libs…>])
# <target> = magcal_<name>; AREAS are other core targets it may use (public: their
# headers are part of this one's interface).
function(magcal_core_area target)
  cmake_parse_arguments(PARSE_ARGV 1 A "" "AREA" "SOURCES;AREAS;PUBLIC;PRIVATE")
  add_library(${target} STATIC ${A_SOURCES})
  string(REPLACE "magcal_" "magcal::" alias ${target})
  add_library(${alias} ALIAS ${target})
  set(staged ${CMAKE_BINARY_DIR}/core-include/${A_AREA})
  if(NOT EXISTS ${staged}/magcal/${A_AREA})
    file(MAKE_DIRECTORY ${staged}/magcal)
    file(CREATE_LINK ${MAGCAL_CORE_INCLUDE}/magcal/${A_AREA} ${staged}/magcal/${A_AREA} SYMBOLIC)
  endif()
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${staged}>)
  target_link_libraries(${target} PUBLIC ${A_AREAS} ${A_PUBLIC} PRIVATE magcal::options ${A_PRIVATE})
  magcal_unity(${target})
endfunction()

add_subdirectory(src/common)   # errors, units, sample tables, digests, number text, dates
add_subdirectory(src/model)    # frames, attitude, error chain, 12-parameter model, site
add_subdirectory(src/geomag)   # coefficient tables -> GeographicLib models, FieldModel
add_subdirectory(src/sim)      # turntable protocol simulator
add_subdirectory(src/calib)    # the paper's staged method, ellipsoid fit, metrics
add_subdirectory(src/estimate) # linear, robust, attitude-free estimators, quality gates
add_subdirectory(src/store)    # the storage interface (implemented in storage/)
add_subdirectory(src/service)  # the submission workflow: reference field -> Calibrate

add_library(magcal_core INTERFACE)
add_library(magcal::core ALIAS magcal_core)
target_link_libraries(magcal_core INTERFACE
  magcal_common magcal_model magcal_geomag_inputs magcal_geomag magcal_sim magcal_calib
  magcal_estimate_options magcal_estimate magcal_store magcal_service)
