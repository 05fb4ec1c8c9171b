# sources of core/store are listed here: target_sources(magcal_core PRIVATE ...)
# The storage interface; the SQLite implementation lives in storage/.
target_sources(magcal_core PRIVATE records.cc timestamp.cc)
