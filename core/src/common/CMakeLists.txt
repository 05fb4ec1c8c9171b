target_sources(magcal_core PRIVATE samples.cc digest.cc linalg.cc number_format.cc iso_date.cc)
