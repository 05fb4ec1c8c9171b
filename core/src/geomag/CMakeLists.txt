# core/geomag: published coefficient tables -> GeographicLib MagneticModel
# files (at build time, by our own converter), and the FieldModel on top.

# The converter cannot live in magcal_geomag: magcal_geomag depends on its output.
add_library(magcal_geomag_tables STATIC coefficient_tables.cc)
target_include_directories(magcal_geomag_tables
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/core/include)
target_link_libraries(magcal_geomag_tables PRIVATE magcal::options)

add_executable(magcal-geomag-convert convert_main.cc)
target_link_libraries(magcal-geomag-convert PRIVATE magcal_geomag_tables magcal::options)

# Fixed, so that rebuilding gives identical .wmm files (reproducible builds):
# the date the conversion code last changed what it writes.
set(MAGCAL_GEOMAG_CONVERSION_DATE "2026-12-13")
set(MAGCAL_GEOMAG_BUILD_DIR ${CMAKE_BINARY_DIR}/geomag CACHE INTERNAL
    "Directory of the generated GeographicLib magnetic models")
set(_geomag_data ${PROJECT_SOURCE_DIR}/data/geomag)
set(_geomag_outputs)
foreach(_model igrf14:igrf:igrf14coeffs.txt igrf13:igrf:igrf13coeffs.txt wmm2025:wmm:WMM2025.COF)
  string(REPLACE ":" ";" _parts ${_model})
  list(GET _parts 0 _name)
  list(GET _parts 1 _format)
  list(GET _parts 2 _input)
  set(_out ${MAGCAL_GEOMAG_BUILD_DIR}/${_name}.wmm)
  add_custom_command(
    OUTPUT ${_out} ${_out}.cof
    COMMAND magcal-geomag-convert --format ${_format} --input ${_geomag_data}/${_input}
            --name ${_name} --output-dir ${MAGCAL_GEOMAG_BUILD_DIR}
            --conversion-date ${MAGCAL_GEOMAG_CONVERSION_DATE}
    DEPENDS magcal-geomag-convert ${_geomag_data}/${_input}
    COMMENT "Converting ${_input} to GeographicLib ${_name}.wmm"
    VERBATIM)
  list(APPEND _geomag_outputs ${_out} ${_out}.cof)
endforeach()
add_custom_target(magcal_geomag_models ALL DEPENDS ${_geomag_outputs})

include(GNUInstallDirs)
# Installed beside the server (magcal-server package), where DefaultGeomagDirectory() looks.
install(FILES ${_geomag_outputs} DESTINATION ${CMAKE_INSTALL_DATADIR}/magcal/geomag COMPONENT server)

# Model names and site dates, which the wire schema and the clients need without
# GeographicLib; the FieldModel on top of GeographicLib.
magcal_core_area(magcal_geomag_inputs AREA geomag
  SOURCES site_inputs.cc
  AREAS magcal_common)
magcal_core_area(magcal_geomag AREA geomag
  SOURCES field_model.cc
  AREAS magcal_geomag_inputs
  PRIVATE PkgConfig::GEOGRAPHICLIB)
add_dependencies(magcal_geomag magcal_geomag_models)
# The build tree's models, the fallback of DefaultGeomagDirectory() (field_model.h).
target_compile_definitions(magcal_geomag PRIVATE
  "MAGCAL_GEOMAG_BUILD_DIR=\"${MAGCAL_GEOMAG_BUILD_DIR}\"")
