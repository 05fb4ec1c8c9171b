# tests of core/estimate
magcal_add_test(estimate_estimators_test SOURCES estimators_test.cc LIBS magcal::core)
magcal_add_test(estimate_acceptance_test SOURCES acceptance_test.cc LIBS magcal::core)
magcal_add_test(estimate_gates_test SOURCES gates_test.cc LIBS magcal::core)
magcal_add_test(estimate_uncertainty_test SOURCES uncertainty_test.cc LIBS magcal::core COST 50)
magcal_add_test(estimate_real_data_test SOURCES real_data_test.cc
  LIBS magcal::core magcal_test_paths)
# robust_costs_test.cc tests the robust fit's private cost functions
# (core/src/estimate/robust_costs.h) against Ceres' automatic differentiation.
magcal_add_test(estimate_robust_costs_test SOURCES robust_costs_test.cc
  LIBS magcal::core Ceres::ceres)
target_include_directories(estimate_robust_costs_test PRIVATE
  ${PROJECT_SOURCE_DIR}/core/src/estimate)
# solver_log_test.cc makes Ceres itself complain (a rank-deficient covariance) and checks
# that the message reaches RouteSolverLog's sink, not stderr.
magcal_add_test(estimate_solver_log_test SOURCES solver_log_test.cc
  LIBS magcal::core Ceres::ceres)
magcal_add_test(estimate_installation_test SOURCES installation_test.cc LIBS magcal::core)
magcal_add_test(estimate_acceptance_check_test SOURCES acceptance_check_test.cc LIBS magcal::core)
# thermal_fit_test.cc also checks the private χ² functions (core/src/estimate/chi_square.h).
magcal_add_test(estimate_thermal_fit_test SOURCES thermal_fit_test.cc LIBS magcal::core)
target_include_directories(estimate_thermal_fit_test PRIVATE
  ${PROJECT_SOURCE_DIR}/core/src/estimate)
# sweep_checks_test.cc tests the private check of the raw angles (core/src/estimate/acquisition_checks.h).
magcal_add_test(estimate_sweep_checks_test SOURCES sweep_checks_test.cc LIBS magcal::core)
target_include_directories(estimate_sweep_checks_test PRIVATE
  ${PROJECT_SOURCE_DIR}/core/src/estimate)
