# sources of core/geomag are listed here: target_sources(magcal_core PRIVATE ...)
