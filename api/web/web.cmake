# Included by api/CMakeLists.txt: compiles the pages' files (api/web/src) and Chart.js
# (api/web/node_modules, installed by `npm ci` from package-lock.json, which
# deploy/install-deps.sh runs) into magcal_api, so the server itself serves them:
# no CDN, no request leaves the server.
set(MAGCAL_WEB_DIR ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(MAGCAL_CHARTJS ${MAGCAL_WEB_DIR}/node_modules/chart.js/dist/chart.umd.js)
if(NOT EXISTS ${MAGCAL_CHARTJS})
  message(WARNING "Chart.js is not installed in api/web/node_modules (run deploy/install-deps.sh, "
                  "or npm ci in api/web): the report pages will have no charts.")
endif()
file(GLOB MAGCAL_WEB_SOURCES CONFIGURE_DEPENDS ${MAGCAL_WEB_DIR}/src/*)
set(magcal_web_entries "chart.umd.js=${MAGCAL_CHARTJS}")
foreach(f IN LISTS MAGCAL_WEB_SOURCES)
  get_filename_component(n ${f} NAME)
  string(APPEND magcal_web_entries "|${n}=${f}")
endforeach()
set(magcal_web_depends ${MAGCAL_WEB_SOURCES} ${MAGCAL_WEB_DIR}/embed.cmake)
if(EXISTS ${MAGCAL_CHARTJS})
  list(APPEND magcal_web_depends ${MAGCAL_CHARTJS})
endif()
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  COMMAND ${CMAKE_COMMAND} "-DFILES=${magcal_web_entries}"
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc -P ${MAGCAL_WEB_DIR}/embed.cmake
  DEPENDS ${magcal_web_depends}
  COMMENT "Embedding the report pages and Chart.js"
  VERBATIM)
target_sources(magcal_api PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc src/page_handlers.cc)
target_include_directories(magcal_api PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
