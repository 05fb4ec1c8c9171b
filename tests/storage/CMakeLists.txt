# tests of storage
magcal_add_test(storage_test
  SOURCES sqlite_store_test.cc store_behaviour_test.cc store_stations_test.cc migration_test.cc
          store_thermal_test.cc store_products_test.cc
          timestamp_test.cc
          raw_codec_test.cc
  LIBS magcal::storage magcal_test_support SQLite::SQLite3 ZLIB::ZLIB)
# raw_codec_test.cc tests the store's private codec (storage/src/raw_codec.h) directly.
target_include_directories(storage_test PRIVATE ${PROJECT_SOURCE_DIR}/storage/src)
magcal_add_test(storage_concurrency_test
  SOURCES concurrency_test.cc
  LIBS magcal::storage magcal_test_support Threads::Threads)
magcal_add_test(storage_crash_test
  SOURCES crash_test.cc
  LIBS magcal::storage magcal_test_support)
# The PostgreSQL store against a server each test process starts for itself (initdb, a free
# loopback port, a temporary directory: no two tests share anything). Fails, naming
# deploy/install-deps.sh, where the PostgreSQL 15 server binaries are missing.
# The private PostgreSQL server of a test process, also used by tests/server's replica tests.
add_library(magcal_postgres_test_server STATIC postgres_test_server.cc)
target_include_directories(magcal_postgres_test_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magcal_postgres_test_server
  PUBLIC GTest::gtest magcal_test_support
  PRIVATE magcal::options magcal::core PkgConfig::LIBPQ)
magcal_add_test(storage_postgres_test
  SOURCES postgres_store_test.cc postgres_replica_test.cc store_behaviour_test.cc
          store_stations_test.cc store_thermal_test.cc store_products_test.cc
  LIBS magcal::storage magcal_postgres_test_server PkgConfig::LIBPQ Threads::Threads ZLIB::ZLIB
  COST 20)
