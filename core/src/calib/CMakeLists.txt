# sources of core/calib are listed here: target_sources(magcal_core PRIVATE ...)
target_sources(magcal_core PRIVATE ellipsoid_fit.cc metrics.cc staged.cc sweep_extremes.cc)
