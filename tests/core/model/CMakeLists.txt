# tests of core/model
magcal_add_test(model_frames_test SOURCES frames_test.cc error_chain_test.cc LIBS magcal::core)
