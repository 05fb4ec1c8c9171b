#!/usr/bin/env bash
# Installs what is missing, then builds and runs every test twice: a plain
# build with warnings as errors, and an ASan+UBSan build. Exits non-zero on
# any failure. Set MAGCAL_TEST_SKIP_SANITIZE=1 to run only the plain build.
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
if [[ "${MAGCAL_TEST_SKIP_SANITIZE:-0}" != 1 ]]; then
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    run_suite asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGCAL_SANITIZE=ON -DMAGCAL_BUILD_BENCHMARKS=OFF
fi
echo "== magcal tests: all suites passed"
