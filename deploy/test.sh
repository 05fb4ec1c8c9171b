#!/usr/bin/env bash
# Installs what is missing, then builds and runs every test twice: a plain
# build with warnings as errors, and an ASan+UBSan build (any report fails the
# run). Exits non-zero on the first failure.
#   deploy/test.sh                        both suites (what CI runs)
#   MAGCAL_TEST_SANITIZE=0 deploy/test.sh the plain suite only (quicker, local use)
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
jobs=$(nproc)
t0=$SECONDS
# One compiler cache under build/, shared with the container build of
# deploy/container-smoke.sh (same flags as the plain suite, paths made relative).
# ccache hashes the locale variables: fix them to the image's (deploy/Dockerfile).
export CCACHE_DIR=${CCACHE_DIR:-$PWD/build/ccache} CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=1 \
  CCACHE_COMPILERCHECK=content CCACHE_MAXSIZE=${CCACHE_MAXSIZE:-5G} LANG=C.UTF-8
unset LC_ALL LC_CTYPE LC_MESSAGES

run_suite() {  # name, extra cmake args...
  local name=$1; shift
  local dir=build/$name start=$SECONDS
  echo "== magcal tests: $name build ($dir)"
  cmake -S . -B "$dir" -DMAGCAL_WERROR=ON "$@" >/dev/null
  cmake --build "$dir" -j"$jobs"
  ctest --test-dir "$dir" --output-on-failure -j"$jobs" --timeout 900
  echo "== magcal tests: $name suite passed in $((SECONDS - start)) s"
}

run_suite plain -DCMAKE_BUILD_TYPE=RelWithDebInfo
if [[ "${MAGCAL_TEST_SANITIZE:-1}" != 0 ]]; then
  # halt_on_error: a UBSan finding fails its test instead of scrolling past.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    run_suite asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
      -DMAGCAL_SANITIZE=ON -DMAGCAL_BUILD_BENCHMARKS=OFF
fi
echo "== magcal tests: all suites passed in $((SECONDS - t0)) s"
