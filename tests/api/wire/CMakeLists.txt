magcal_add_test(api_wire_test
  SOURCES json_request_test.cc csv_request_test.cc gzip_test.cc resources_test.cc limits_test.cc
          json_fast_path_test.cc csv_fast_path_test.cc
  LIBS magcal::wire magcal_test_paths)
# json_fast_path_test.cc compares the JSON fast path with nlohmann's parser through the
# wire's internal header, over the fuzz corpus too.
target_include_directories(api_wire_test PRIVATE ${PROJECT_SOURCE_DIR}/api/wire/src)
