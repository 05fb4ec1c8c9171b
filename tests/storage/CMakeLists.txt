# tests of storage
magcal_add_test(storage_test
  SOURCES sqlite_store_test.cc migration_test.cc timestamp_test.cc
  LIBS magcal::storage SQLite::SQLite3)
magcal_add_test(storage_concurrency_test
  SOURCES concurrency_test.cc
  LIBS magcal::storage Threads::Threads)
magcal_add_test(storage_crash_test
  SOURCES crash_test.cc
  LIBS magcal::storage)
