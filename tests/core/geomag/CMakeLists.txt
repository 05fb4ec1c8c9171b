magcal_add_test(core_geomag_test
  SOURCES converter_test.cc site_inputs_test.cc published_values_test.cc
          field_model_edge_test.cc field_model_concurrency_test.cc
  LIBS magcal::core magcal_geomag_tables PkgConfig::GEOGRAPHICLIB Threads::Threads
       magcal_test_paths)
