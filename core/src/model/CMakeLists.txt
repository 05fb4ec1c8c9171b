target_sources(magcal_core PRIVATE frames.cc sensor_model.cc error_chain.cc)
