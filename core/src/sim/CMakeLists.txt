# sources of core/sim are listed here: target_sources(magcal_core PRIVATE ...)
