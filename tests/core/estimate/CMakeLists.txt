# tests of core/estimate
magcal_add_test(estimate_estimators_test SOURCES estimators_test.cc LIBS magcal::core)
