# core/estimate: linear, robust and attitude-free estimators, sweep summaries,
# identifiability, coverage, quality gates and Calibrate (Ceres).
# The options a caller may set (methods, gate limits and their table) are a library
# of their own, so that the wire schema and the clients can check them without Ceres.
magcal_core_area(magcal_estimate_options AREA estimate
  SOURCES calibration_options.cc
  HEADERS calibration_options.h gate.h
  AREAS magcal_common)
magcal_core_area(magcal_estimate AREA estimate
  SOURCES
    acceptance_check.cc
    acquisition_checks.cc
    acquisition_gates.cc
    coverage.cc
    ellipsoid.cc
    fit_data.cc
    held_out.cc
    held_out_scatter.cc
    identifiability.cc
    installation.cc
    installation_fit.cc
    installation_gates.cc
    calibrate.cc
    linear.cc
    noise_model.cc
    quality_gates.cc
    robust.cc
    robust_costs.cc
    solver_log.cc
    staged_std.cc
    sweep_summary.cc
    chi_square.cc
    thermal_fit.cc
    thermal_gls.cc
    thermal_verdict.cc
    thermal_run.cc
  AREAS magcal_calib magcal_estimate_options
  PRIVATE Ceres::ceres Threads::Threads)
