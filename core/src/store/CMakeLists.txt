# core/store: the storage interface, its records and timestamps; storage/ implements it.
magcal_core_area(magcal_store AREA store
  SOURCES records.cc timestamp.cc
  AREAS magcal_model)
