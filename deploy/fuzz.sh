#!/usr/bin/env bash
# Builds magcal's libFuzzer targets (tests/fuzz) with Debian's clang-14 under
# AddressSanitizer + UndefinedBehaviorSanitizer in build/fuzz (a build directory of their
# own) and runs each for SECONDS (default 60) from a copy of its committed seed corpus.
#   deploy/fuzz.sh [SECONDS] [TARGET...]    targets: json_ingest csv_ingest query date
# Prints one line per target: "fuzz: TARGET runs=N seconds=S" (N from libFuzzer's stats);
# exits non-zero on the first crash, leak, sanitizer report or out-of-memory, leaving the
# reproducer in build/fuzz/findings/TARGET/. Needs clang-14 and libclang-rt-14-dev
# (deploy/install-deps.sh). Runs under nice -n 19: the machine is shared.
# STATUS (issue 14): written, not yet built or run — the session that wrote it had no CPU
# time left for a clang-14 ASan build of core; the first run must confirm it builds.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
[[ ${#targets[@]} -eq 0 ]] && targets=(json_ingest csv_ingest query date)
declare -A corpus=([json_ingest]=json [csv_ingest]=csv [query]=query [date]=date)

export CCACHE_DIR="${CCACHE_DIR:-/var/cache/magcal/ccache}" CCACHE_BASEDIR="$PWD" \
  CCACHE_NOHASHDIR=1 CCACHE_COMPILERCHECK=content LANG=C.UTF-8
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link" \
  -DMAGCAL_SANITIZE=ON -DMAGCAL_FUZZ=ON -DMAGCAL_BUILD_BENCHMARKS=OFF >/dev/null
nice -n 19 ninja -C build/fuzz -j2 "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
for t in "${targets[@]}"; do
  work="build/fuzz/corpus/$t"
  findings="build/fuzz/findings/$t"
  mkdir -p "$work" "$findings"
  cp -n "tests/fuzz/corpus/${corpus[$t]}/"* "$work/" 2>/dev/null || true
  log="build/fuzz/$t.log"
  # -rss_limit_mb: a parser that allocates without bound fails here, not in production.
  if ! nice -n 19 "build/fuzz/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=2048 \
      -max_len=65536 -timeout=10 -print_final_stats=1 -artifact_prefix="$findings/" \
      "$work" >"$log" 2>&1; then
    tail -n 60 "$log" >&2
    echo "fuzz: $t FAILED (reproducer in $findings/)" >&2
    exit 1
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  echo "fuzz: $t runs=${runs:-?} seconds=$seconds"
done
