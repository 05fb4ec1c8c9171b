# sources of core/service (the submission workflow: reference field -> Calibrate)
target_sources(magcal_core PRIVATE calibration_workflow.cc)
