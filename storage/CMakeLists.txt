# magcal_storage: the SQLite and PostgreSQL implementations of core's store interface.
# Numbered migrations (migrations/NNNN_name.sql for SQLite, migrations/postgresql/NNNN_name.sql
# for PostgreSQL) are embedded at configure time into generated sources; editing one re-runs
# CMake. The lists are explicit so the order (and the schema version each file produces) is
# written down here, not taken from a glob.
set(MAGCAL_MIGRATIONS
  migrations/0001_initial.sql
  migrations/0002_api_keys.sql
  migrations/0003_zstd_codec.sql
  migrations/0004_stations.sql
  migrations/0005_station_run_ordinals.sql
  migrations/0006_thermal_sets.sql
  migrations/0007_products.sql)
set(MAGCAL_POSTGRES_MIGRATIONS
  migrations/postgresql/0001_initial.sql
  migrations/postgresql/0002_zstd_codec.sql
  migrations/postgresql/0003_stations.sql
  migrations/postgresql/0004_station_run_ordinals.sql
  migrations/postgresql/0005_thermal_sets.sql
  migrations/postgresql/0006_products.sql)

# Writes ${output} from src/migrations_embedded.cc.in: the migrations of `list` as the
# functions ${list_function}() and ${latest_function}() (declared in migrations.h).
function(magcal_embed_migrations output list_function latest_function)
  set(MAGCAL_MIGRATION_ENTRIES "")
  set(expected 1)
  foreach(migration IN LISTS ARGN)
    get_filename_component(name ${migration} NAME_WE)
    string(SUBSTRING "${name}" 0 4 number)
    math(EXPR number_value "1${number} - 10000")  # "0001" -> 1 without octal surprises
    if(NOT number_value EQUAL expected)
      message(FATAL_ERROR "storage migration ${migration} is out of sequence: expected number ${expected}")
    endif()
    file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${migration} sql)
    string(APPEND MAGCAL_MIGRATION_ENTRIES
      "    Migration{${expected}, \"${name}\", R\"magcal_sql(${sql})magcal_sql\"},\n")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${migration})
    math(EXPR expected "${expected} + 1")
  endforeach()
  set(MAGCAL_MIGRATION_LIST_FUNCTION ${list_function})
  set(MAGCAL_MIGRATION_LATEST_FUNCTION ${latest_function})
  configure_file(src/migrations_embedded.cc.in ${output} @ONLY)
endfunction()
magcal_embed_migrations(${CMAKE_CURRENT_BINARY_DIR}/migrations_embedded.cc
  Migrations LatestSchemaVersion ${MAGCAL_MIGRATIONS})
magcal_embed_migrations(${CMAKE_CURRENT_BINARY_DIR}/postgres_migrations_embedded.cc
  PostgresMigrations PostgresLatestSchemaVersion ${MAGCAL_POSTGRES_MIGRATIONS})

add_library(magcal_storage
  src/api_key_token.cc
  src/store_rules.cc
  src/sqlite_connection.cc
  src/sqlite_checkpointer.cc
  src/sqlite_store.cc
  src/sqlite_calibrations.cc
  src/sqlite_thermal.cc
  src/sqlite_api_keys.cc
  src/sqlite_stations.cc
  src/sqlite_products.cc
  src/postgres_connection.cc
  src/postgres_pool.cc
  src/postgres_store.cc
  src/postgres_calibrations.cc
  src/postgres_thermal.cc
  src/postgres_api_keys.cc
  src/postgres_stations.cc
  src/postgres_products.cc
  src/raw_codec.cc
  src/sqlite_dump.cc
  src/postgres_dump.cc
  src/store_migration.cc
  src/plain_tables.cc
  ${CMAKE_CURRENT_BINARY_DIR}/migrations_embedded.cc
  ${CMAKE_CURRENT_BINARY_DIR}/postgres_migrations_embedded.cc)
add_library(magcal::storage ALIAS magcal_storage)
target_include_directories(magcal_storage
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(magcal_storage
  PUBLIC magcal::store
  PRIVATE magcal::options SQLite::SQLite3 ZLIB::ZLIB PkgConfig::ZSTD PkgConfig::LIBPQ)
# One batch per backend: the SQLite and PostgreSQL files each name their own Connection,
# statements and migration list. The two dump files see both backends' Connection (through
# store_dump.h), so each is compiled alone.
magcal_unity(magcal_storage
  GROUP shared src/api_key_token.cc src/store_rules.cc src/raw_codec.cc src/store_migration.cc
               src/plain_tables.cc
  GROUP sqlite src/sqlite_connection.cc src/sqlite_checkpointer.cc src/sqlite_store.cc
               src/sqlite_calibrations.cc
  src/sqlite_thermal.cc src/sqlite_api_keys.cc src/sqlite_stations.cc
               ${CMAKE_CURRENT_BINARY_DIR}/migrations_embedded.cc
  GROUP postgres src/postgres_connection.cc src/postgres_pool.cc src/postgres_store.cc
                 src/postgres_calibrations.cc
  src/postgres_thermal.cc src/postgres_api_keys.cc src/postgres_stations.cc
                 ${CMAKE_CURRENT_BINARY_DIR}/postgres_migrations_embedded.cc)
