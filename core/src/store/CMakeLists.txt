# sources of core/store are listed here: target_sources(magcal_core PRIVATE ...)
