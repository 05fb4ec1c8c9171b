# sources of core/estimate are listed here: target_sources(magcal_core PRIVATE ...)
