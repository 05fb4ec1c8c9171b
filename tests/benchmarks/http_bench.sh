#!/usr/bin/env bash
# HTTP benchmarks of magcal-server (docs/benchmarks.md, section "HTTP service").
#   tests/benchmarks/http_bench.sh BUILD_DIR     (a Release build with benchmarks)
# Needs wrk (apt-get install wrk) and curl. Starts its own server on a free port.
set -euo pipefail
build=${1:?build dir}
work=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
"$build/tests/benchmarks/magcal-http-make-body" json "$work/body.json"
"$build/tests/benchmarks/magcal-http-make-body" csv "$work/body.csv"
/usr/bin/time -v "$build/server/magcal-server" --listen 127.0.0.1:0 --port-file "$work/port" \
  --db "$work/magcal.db" --threads 64 2>"$work/server.log" &
pid=$!
for _ in $(seq 200); do [[ -s "$work/port" ]] && break; sleep 0.05; done
port=$(cat "$work/port")
base="http://127.0.0.1:$port"
echo "JSON body: $(stat -c %s "$work/body.json") bytes; CSV body: $(stat -c %s "$work/body.csv") bytes"
for i in 1 2 3; do
  curl -s -o /dev/null -w "POST JSON %{http_code} %{time_total}s\n" -H 'Content-Type: application/json' \
    --data-binary @"$work/body.json" "$base/v1/sensors/BENCH-1/calibrations"
done
q='latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01&model=igrf13&method=robust'
for i in 1 2 3; do
  curl -s -o /dev/null -w "POST CSV %{http_code} %{time_total}s\n" -H 'Content-Type: text/csv' \
    --data-binary @"$work/body.csv" "$base/v1/sensors/BENCH-2/calibrations?$q"
done
wrk -t2 -c32 -d15s --latency "$base/v1/sensors/BENCH-1/parameters"
kill -TERM "$pid"; wait "$pid" || true
grep -E "Maximum resident set size|Elapsed" "$work/server.log" || true
