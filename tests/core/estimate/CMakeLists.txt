# tests of core/estimate
magcal_add_test(estimate_estimators_test SOURCES estimators_test.cc LIBS magcal::core)
magcal_add_test(estimate_acceptance_test SOURCES acceptance_test.cc LIBS magcal::core)
magcal_add_test(estimate_gates_test SOURCES gates_test.cc LIBS magcal::core)
magcal_add_test(estimate_uncertainty_test SOURCES uncertainty_test.cc LIBS magcal::core COST 50)
magcal_add_test(estimate_real_data_test SOURCES real_data_test.cc LIBS magcal::core)
target_compile_definitions(estimate_real_data_test PRIVATE
  MAGCAL_TEST_REAL_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/real")
