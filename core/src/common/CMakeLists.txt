# core/common: errors, angles, sample tables, SHA-256 and random hex, number text, memory advice.
magcal_core_area(magcal_common AREA common
  SOURCES samples.cc digest.cc linalg.cc number_format.cc iso_date.cc memory_advice.cc
  PUBLIC Eigen3::Eigen
  PRIVATE OpenSSL::Crypto)
