# Google Benchmark programs; results are recorded in docs/benchmarks.md.
# magcal_add_benchmark(NAME SOURCES... [LIBS ...])
function(magcal_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE magcal::options benchmark::benchmark ${ARG_LIBS})
endfunction()

magcal_add_benchmark(field_benchmark SOURCES field_benchmark.cc LIBS magcal::core)
magcal_add_benchmark(estimate_benchmark SOURCES estimate_benchmark.cc LIBS magcal::core)
magcal_add_benchmark(staged_benchmark SOURCES staged_benchmark.cc LIBS magcal::core)
magcal_add_benchmark(storage_benchmark SOURCES storage_benchmark.cc LIBS magcal::storage)
magcal_add_benchmark(magcal-http-make-body SOURCES http_make_body.cc LIBS magcal::core magcal::wire)
