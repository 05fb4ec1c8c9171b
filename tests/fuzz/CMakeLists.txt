# libFuzzer targets (issue 14), built only by deploy/fuzz.sh: clang-14 with
# -DMAGCAL_FUZZ=ON -DMAGCAL_SANITIZE=ON in a build directory of their own.
# Not yet built or run (see deploy/fuzz.sh, STATUS).
foreach(target json_ingest csv_ingest query date)
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_link_libraries(fuzz_${target} PRIVATE magcal::options magcal::api magcal::wire magcal::core
                                               PkgConfig::HTTPLIB)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
