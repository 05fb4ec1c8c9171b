#!/usr/bin/env bash
# Installs what is missing, then builds and runs every test twice: a plain
# build with warnings as errors, and an ASan+UBSan build (any report fails the
# run). Exits non-zero on the first failure.
#   deploy/test.sh                        both suites (what CI runs)
#   MAGCAL_TEST_SANITIZE=0 deploy/test.sh the plain suite only (quicker, local use)
# Both suites run in one CTest schedule (build/CTestTestfile.cmake lists both
# trees; the sanitized tests are named asan:...), so the two cores stay busy
# until the last test. Every stage prints a timing line (deploy/lib/ci-stage.sh);
# the compiler cache lives outside the work tree (/var/cache/magcal/ccache) and
# survives between clones.
set -euo pipefail
cd "$(dirname "$0")/.."
source deploy/lib/ci-stage.sh
source deploy/lib/ccache.sh
stage install deploy/install-deps.sh
magcal_ccache_env
jobs=$(nproc)
sanitize=${MAGCAL_TEST_SANITIZE:-1}
t0=$SECONDS

# configure DIR CMAKE_ARGS...: a Ninja build tree (one made by another generator is
# started again: CMake cannot switch generators in place).
configure() {
  local dir=$1
  shift
  if [[ -f $dir/CMakeCache.txt ]] && ! grep -qx 'CMAKE_GENERATOR:INTERNAL=Ninja' "$dir/CMakeCache.txt"; then
    rm -rf "$dir"
  fi
  cmake -S . -B "$dir" -G Ninja -DMAGCAL_WERROR=ON "$@" >/dev/null
}

ccache --zero-stats >/dev/null
configure build/plain -DCMAKE_BUILD_TYPE=RelWithDebInfo
stage build-plain cmake --build build/plain -j"$jobs"
suites=(plain)
if [[ $sanitize != 0 ]]; then
  configure build/asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
    -DMAGCAL_SANITIZE=ON -DMAGCAL_BUILD_BENCHMARKS=OFF -DMAGCAL_TEST_PREFIX=asan:
  stage build-asan cmake --build build/asan -j"$jobs"
  suites+=(asan)
fi
echo "== ccache: $(ccache --print-stats | awk -F'\t' '$1=="direct_cache_hit"{d=$2} $1=="preprocessed_cache_hit"{p=$2} $1=="cache_miss"{m=$2} END{t=d+p+m; printf "%d hits, %d misses (%.0f %% hit rate) in the builds of this run", d+p, m, t ? 100*(d+p)/t : 0}')"

# One CTest schedule over both trees. halt_on_error: a UBSan finding fails its test
# instead of scrolling past (the options are read by the sanitized binaries only).
printf 'subdirs("%s")\n' "${suites[@]}" >build/CTestTestfile.cmake
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Twice as many tests at once as there are cores: many of them wait (servers starting, fsync,
# deliberate slow clients), and at one per core the plain suite kept the cores only half busy
# (user+sys 177 s in 177 s of wall time on 2 cores, /usr/bin/time ctest -j2).
stage test ctest --test-dir build --output-on-failure -j"$((2 * jobs))" --timeout 900 | tee build/ctest.log
# Per-suite sums of the test times (the two suites ran interleaved, so these add up to
# more than the stage's wall time).
awk '/Test +#[0-9]+: /{name=$4; t=$(NF-1); if (name ~ /^asan:/) a+=t; else p+=t}
     END{printf "== test time summed per suite: plain %.0f s, asan %.0f s\n", p, a}' build/ctest.log
echo "== magcal tests: all suites passed in $((SECONDS - t0)) s"
