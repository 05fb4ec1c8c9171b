#!/usr/bin/env bash
# HTTP benchmarks of magcal-server (docs/benchmarks.md, section "HTTP service"):
#   1. POST of one full repetition (~390 000 samples) end to end, JSON and CSV:
#      wall time as curl sees it (upload, parse, solve, store, answer) and the
#      server's peak memory above its idle level, as a multiple of the body size.
#      Each POST runs on a freshly started server, so that the kernel's
#      high-water mark (VmHWM) belongs to that one request.
#   2. GET of a sensor's current parameters with keep-alive at 32 connections
#      (wrk, 2 threads, 15 s), with its latency distribution.
#
#   tests/benchmarks/http_bench.sh BUILD_DIR [REPEATS]
#
# BUILD_DIR: a build with MAGCAL_BUILD_BENCHMARKS=ON (Release or RelWithDebInfo).
# Needs wrk and curl (apt-get install wrk curl). Loopback only; every server it
# starts is its own, on a free port, with a temporary database.
set -euo pipefail
build=${1:?usage: http_bench.sh BUILD_DIR [REPEATS]}
repeats=${2:-3}
server_bin=$build/server/magcal-server
make_body=$build/tests/benchmarks/magcal-http-make-body
for f in "$server_bin" "$make_body"; do
  [[ -x $f ]] || { echo "http_bench: $f is missing (build with -DMAGCAL_BUILD_BENCHMARKS=ON)" >&2; exit 2; }
done
command -v wrk >/dev/null || { echo "http_bench: wrk is missing (apt-get install wrk)" >&2; exit 2; }

work=$(mktemp -d)
bench_name=http_bench
source "$(dirname "$0")/lib/bench_server.sh"
trap 'stop_server; rm -rf "$work"' EXIT

echo "machine: $(nproc) cores, $(awk '/model name/ {$1=$2=$3=""; print; exit}' /proc/cpuinfo | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
"$make_body" json "$work/body.json" 2>/dev/null
"$make_body" csv "$work/body.csv" 2>/dev/null
json_bytes=$(stat -c %s "$work/body.json")
csv_bytes=$(stat -c %s "$work/body.csv")
echo "bodies: JSON $json_bytes bytes, CSV $csv_bytes bytes (one repetition, $(($(wc -l <"$work/body.csv") - 1)) samples)"

site='latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01&model=igrf13&method=robust'
printf '\n%-6s %-4s %8s %10s %10s %9s\n' format run status "time (s)" "peak MiB" "peak/body"
for format in json csv; do
  if [[ $format == json ]]; then
    type=application/json; url_suffix=""; bytes=$json_bytes
  else
    type=text/csv; url_suffix="?$site"; bytes=$csv_bytes
  fi
  for run in $(seq "$repeats"); do
    start_server --threads 8
    idle_kib=$(kib VmRSS)
    read -r code seconds < <(curl -s -o "$work/answer.json" -w '%{http_code} %{time_total}\n' \
      -H "Content-Type: $type" --data-binary @"$work/body.$format" \
      "$base/v1/sensors/BENCH-$format-$run/calibrations$url_suffix")
    peak_kib=$(kib VmHWM)
    stop_server
    [[ $code == 201 ]] || { echo "http_bench: POST $format answered $code: $(head -c 400 "$work/answer.json")" >&2; exit 1; }
    awk -v f="$format" -v r="$run" -v c="$code" -v s="$seconds" -v p="$peak_kib" -v i="$idle_kib" -v b="$bytes" \
      'BEGIN { printf "%-6s %-4s %8s %10.3f %10.1f %9.2f\n", f, r, c, s, (p - i) / 1024, (p - i) * 1024 / b }'
  done
done

echo
echo "GET /v1/sensors/BENCH-1/parameters, keep-alive, 32 connections (server --threads 40):"
start_server --threads 40
curl -s -o /dev/null -H 'Content-Type: application/json' --data-binary @"$work/body.json" \
  "$base/v1/sensors/BENCH-1/calibrations"
[[ $(curl -s -o /dev/null -w '%{http_code}' "$base/v1/sensors/BENCH-1/parameters") == 200 ]] \
  || { echo "http_bench: no parameters to read" >&2; exit 1; }
wrk -t2 -c32 -d15s --latency "$base/v1/sensors/BENCH-1/parameters"
stop_server
