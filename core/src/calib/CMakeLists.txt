# sources of core/calib are listed here: target_sources(magcal_core PRIVATE ...)
