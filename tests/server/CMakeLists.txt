# Black-box tests: the real magcal-server binary on a free loopback port, started and spoken
# to by magcal_test_support (tests/support/).

magcal_add_test(magcal_server_smoke_test
  SOURCES server_smoke_test.cc
  LIBS magcal_test_support magcal::version nlohmann_json::nlohmann_json)

# When the server re-executes itself for huge pages (white-box, server/src).
magcal_add_test(magcal_huge_pages_test
  SOURCES huge_pages_test.cc
  LIBS magcal_server_cli)

# `magcal-server --version`: the release version and the revision, one line, nothing else.
string(REPLACE "." "\\." _magcal_version_re "${PROJECT_VERSION}")
add_test(NAME ${MAGCAL_TEST_PREFIX}magcal_server_version COMMAND magcal-server --version)
set_tests_properties(${MAGCAL_TEST_PREFIX}magcal_server_version PROPERTIES
  PASS_REGULAR_EXPRESSION "^magcal-server ${_magcal_version_re} \\(revision [A-Za-z0-9._+~-]+\\)\n$")

magcal_add_test(magcal_server_calibration_test
  SOURCES server_calibration_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json)

# The thermal-model route over stored plateau calibrations (docs/spec/api.md §10).
magcal_add_test(magcal_server_thermal_test
  SOURCES server_thermal_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json)

# What GET answers reuse, and when a write shows (api/src/read_cache.h).
magcal_add_test(magcal_server_read_cache_test
  SOURCES server_read_cache_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json)

magcal_add_test(magcal_server_figures_test
  SOURCES server_figures_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json)

# The DCC certificates (docs/spec/api.md §6.5), validated offline by libxml2's xmllint against
# data/dcc (deploy/install-deps.sh installs libxml2-utils).
find_program(MAGCAL_XMLLINT xmllint)
if(MAGCAL_XMLLINT)
  magcal_add_test(magcal_server_certificate_test
    SOURCES server_certificate_test.cc
    LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json
         LibXml2::LibXml2)
  target_compile_definitions(magcal_server_certificate_test PRIVATE
    MAGCAL_XMLLINT="${MAGCAL_XMLLINT}" MAGCAL_DCC_DIR="${PROJECT_SOURCE_DIR}/data/dcc")
else()
  message(WARNING "xmllint not found: magcal_server_certificate_test is not registered")
endif()

# The hostile-input battery, directly and through deploy/nginx's config.
magcal_add_test(magcal_hostile_input_test
  SOURCES hostile_input_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json
  COST 50)

# Three replicas on one PostgreSQL that the test starts itself (concurrent writers,
# SIGKILLed replicas, a database outage).
magcal_add_test(magcal_server_replicas_test
  SOURCES server_replicas_test.cc
  LIBS magcal_test_support magcal_postgres_test_server magcal::wire magcal::core
       nlohmann_json::nlohmann_json Threads::Threads
  COST 40)

# A station's status and the hold policy across two replicas on one PostgreSQL (model.md §16.3).
magcal_add_test(magcal_server_stations_replicas_test
  SOURCES server_stations_replicas_test.cc
  LIBS magcal_test_support magcal_postgres_test_server magcal::wire magcal::core
       nlohmann_json::nlohmann_json
  COST 20)

# `magcal-server migrate-store` from SQLite to PostgreSQL, black-box round trip.
magcal_add_test(magcal_server_migrate_store_test
  SOURCES server_migrate_store_test.cc
  LIBS magcal_test_support magcal_postgres_test_server magcal::wire magcal::core
       nlohmann_json::nlohmann_json SQLite::SQLite3 ZLIB::ZLIB
  COST 15)

# A /metrics scrape parsed by Prometheus' own text parser (parse_metrics.py, run by
# Debian's python3: tests/support/CMakeLists.txt).
magcal_add_test(magcal_server_metrics_test
  SOURCES server_metrics_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json)

# Stations, check standards, the hold policy (docs/spec/api.md §9, model.md §16).
magcal_add_test(magcal_server_stations_test
  SOURCES server_stations_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json)

# Products: installations, effective sets with their lineage, acceptance checks (docs/spec/api.md §11).
magcal_add_test(magcal_server_products_test
  SOURCES server_products_test.cc
  LIBS magcal_test_support magcal::wire magcal::core nlohmann_json::nlohmann_json)
