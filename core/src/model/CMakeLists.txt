# core/model: frames and attitude, the error chain, the 12-parameter SensorModel, the site.
magcal_core_area(magcal_model AREA model
  SOURCES frames.cc sensor_model.cc error_chain.cc site.cc
  AREAS magcal_common)
