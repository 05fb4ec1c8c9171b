# sources of core/estimate: linear, robust and attitude-free estimators, quality gates
target_sources(magcal_core PRIVATE
  coverage.cc
  ellipsoid.cc
  fit_data.cc
  identifiability.cc
  calibrate.cc
  linear.cc
  noise_model.cc
  quality_gates.cc
  robust.cc
  staged_std.cc
  sweep_summary.cc)
