# magcal_core: the mathematics and domain of magcal. It knows no HTTP, JSON or SQL.
# Each area below adds its own sources to the one library (target_sources).
add_library(magcal_core)
add_library(magcal::core ALIAS magcal_core)
target_include_directories(magcal_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(magcal_core
  PUBLIC Eigen3::Eigen
  PRIVATE magcal::options Ceres::ceres PkgConfig::GEOGRAPHICLIB OpenSSL::Crypto Threads::Threads)

add_subdirectory(src/common)   # errors, units, sample tables
add_subdirectory(src/geomag)   # coefficient tables -> GeographicLib models, FieldModel
add_subdirectory(src/model)    # frames, attitude, error chain, 12-parameter model
add_subdirectory(src/sim)      # turntable protocol simulator
add_subdirectory(src/calib)    # the paper's staged method, ellipsoid fit, metrics
add_subdirectory(src/estimate) # linear, robust, attitude-free estimators, quality gates
add_subdirectory(src/store)    # the storage interface (implemented in storage/)
add_subdirectory(src/service)  # the submission workflow: reference field -> Calibrate
