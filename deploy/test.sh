#!/usr/bin/env bash
# Installs what is missing, then builds and runs every test in a plain build
# with warnings as errors. With MAGCAL_TEST_SANITIZE=1 it then builds and runs
# them all again under ASan+UBSan (about twice the time: not yet in CI, whose
# 2-core budget it would exceed). Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
jobs=$(nproc)

run_suite() {  # name, extra cmake args...
  local name=$1; shift
  local dir=build/$name
  echo "== magcal tests: $name build ($dir)"
  cmake -S . -B "$dir" -DMAGCAL_WERROR=ON "$@" >/dev/null
  cmake --build "$dir" -j"$jobs"
  ctest --test-dir "$dir" --output-on-failure -j"$jobs" --timeout 600
}

run_suite plain -DCMAKE_BUILD_TYPE=RelWithDebInfo
if [[ "${MAGCAL_TEST_SANITIZE:-0}" == 1 ]]; then
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    run_suite asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGCAL_SANITIZE=ON -DMAGCAL_BUILD_BENCHMARKS=OFF
fi
echo "== magcal tests: all suites passed"
