# tests of core/service
magcal_add_test(service_calibration_workflow_test SOURCES calibration_workflow_test.cc
  LIBS magcal::core)
