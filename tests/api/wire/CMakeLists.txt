magcal_add_test(api_wire_test
  SOURCES json_request_test.cc csv_request_test.cc gzip_test.cc resources_test.cc limits_test.cc
  LIBS magcal::wire)
