# sources of core/sim are listed here: target_sources(magcal_core PRIVATE ...)
target_sources(magcal_core PRIVATE simulator.cc sample_csv.cc)
