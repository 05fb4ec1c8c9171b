magcal_add_test(core_common_test SOURCES samples_test.cc digest_test.cc number_format_test.cc iso_date_test.cc LIBS magcal::core)
