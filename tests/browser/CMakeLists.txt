# The report pages in Debian's chromium (headless, driven by playwright-core from
# api/web/node_modules), against the real server. Needs node, chromium, poppler-utils
# and `npm ci` in api/web: deploy/install-deps.sh installs them all.
find_program(MAGCAL_NODE node)
if(NOT MAGCAL_NODE)
  message(WARNING "node not found: the browser test magcal_report_browser_test is not registered")
  return()
endif()
add_test(NAME ${MAGCAL_TEST_PREFIX}magcal_report_browser_test
  COMMAND ${MAGCAL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.mjs)
set(magcal_browser_env
  "MAGCAL_SERVER=$<TARGET_FILE:magcal-server>"
  "MAGCAL_CLI=$<TARGET_FILE:magcal>"
  "MAGCAL_GEOMAG_DIR=${MAGCAL_GEOMAG_BUILD_DIR}"
  "MAGCAL_WEB_DIR=${PROJECT_SOURCE_DIR}/api/web"
  "OUT_DIR=${CMAKE_BINARY_DIR}/browser-test")
# The test measures the full report's time to interactive and writes it to
# browser-test/report-interactive-ms.txt; it judges it only when asked
# (MAGCAL_REPORT_BUDGET_MS=1000 ctest -R browser: ctest passes its environment on),
# since a timing is a benchmark, not a pass/fail test on a shared machine
# (docs/benchmarks.md); for the figure run it alone, as that command does. In the
# suite the two trees' browser tests only exclude each other (one chromium at a time)
# and start early (COST), instead of running serially after everything else.
set_tests_properties(${MAGCAL_TEST_PREFIX}magcal_report_browser_test PROPERTIES
  ENVIRONMENT "${magcal_browser_env}" TIMEOUT 300 RESOURCE_LOCK chromium COST 90)
# The station page (/stations/{id}): every check standard's control charts drawn with their
# lines and rule marks as GET /v1/stations/{id} serves them, `baseline (n of K)` instead of a
# chart, the En numbers against another station (docs/spec/model.md §16). Plain build only:
# it tests the page; the station routes run under ASan in server_stations_test.cc.
if(NOT MAGCAL_SANITIZE)
  add_test(NAME ${MAGCAL_TEST_PREFIX}magcal_station_browser_test
    COMMAND ${MAGCAL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/station_browser_test.mjs)
  set_tests_properties(${MAGCAL_TEST_PREFIX}magcal_station_browser_test PROPERTIES
    ENVIRONMENT "${magcal_browser_env}" TIMEOUT 300 RESOURCE_LOCK chromium COST 60)
  # The product page and the acceptance checks on the sensor page (docs/spec/api.md §11).
  add_test(NAME ${MAGCAL_TEST_PREFIX}magcal_product_browser_test
    COMMAND ${MAGCAL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/product_browser_test.mjs)
  set_tests_properties(${MAGCAL_TEST_PREFIX}magcal_product_browser_test PROPERTIES
    ENVIRONMENT "${magcal_browser_env}" TIMEOUT 300 RESOURCE_LOCK chromium COST 60)
endif()
# The sensor page of a thermal parameter set (docs/spec/api.md §10): each derived parameter
# against temperature, plateau estimates with U bars and the fitted curve. Plain build only,
# like the station page's.
if(NOT MAGCAL_SANITIZE)
  add_test(NAME ${MAGCAL_TEST_PREFIX}magcal_thermal_browser_test
    COMMAND ${MAGCAL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/thermal_browser_test.mjs)
  set_tests_properties(${MAGCAL_TEST_PREFIX}magcal_thermal_browser_test PROPERTIES
    ENVIRONMENT "${magcal_browser_env}" TIMEOUT 300 RESOURCE_LOCK chromium COST 30)
endif()
