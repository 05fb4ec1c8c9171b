#!/usr/bin/env bash
# PostgreSQL against SQLite, and 1 against 3 replicas behind nginx
# (docs/benchmarks.md "PostgreSQL and replicas"):
#   1. POST of one full repetition (JSON, ~390 000 samples, as http_bench.sh) end to end as
#      curl sees it, REPEATS times on each store (a fresh server and database each time);
#   2. GET /v1/sensors/{serial}/parameters with wrk (1 thread, 16 keep-alive connections,
#      SECONDS) directly on each store;
#   3. the same GET through nginx with deploy/nginx's config, with one replica and with
#      three replicas on the PostgreSQL database;
#   4. a station's bookkeeping with 1 000 and 10 000 runs in its history on PostgreSQL
#      (station_benchmark with MAGCAL_BENCH_POSTGRES; docs/benchmarks.md "Stations").
#
#   tests/benchmarks/postgres_bench.sh BUILD_DIR [REPEATS] [SECONDS] [STEPS]
#
# STEPS (default 1234) names the steps to run: `... build/plain 1 5 4` measures the stations only.
#
# Starts its own PostgreSQL 15 (initdb in a temporary directory, 127.0.0.1 on a free port,
# fsync on; as root the server runs as the `postgres` user), its own servers and nginx, all
# on loopback, and removes everything at the end. Needs postgresql-15, nginx, wrk, curl and
# python3 (apt-get install postgresql nginx-light wrk curl python3).
set -euo pipefail
build=${1:?usage: postgres_bench.sh BUILD_DIR [REPEATS] [SECONDS]}
repeats=${2:-3}
seconds=${3:-10}
steps=${4:-1234}
[[ $steps =~ ^[1-4]+$ ]] || { echo "postgres_bench: STEPS is digits of 1-4, not '$steps'" >&2; exit 2; }
src=$(cd "$(dirname "$0")/../.." && pwd)
server_bin=$build/server/magcal-server
make_body=$build/tests/benchmarks/magcal-http-make-body
pgbin=/usr/lib/postgresql/15/bin
for f in "$server_bin" "$make_body" "$build/tests/benchmarks/station_benchmark" "$pgbin/initdb" "$pgbin/pg_ctl" /usr/sbin/nginx; do
  [[ -x $f ]] || { echo "postgres_bench: $f is missing" >&2; exit 2; }
done
for c in wrk curl python3; do
  command -v "$c" >/dev/null || { echo "postgres_bench: $c is missing" >&2; exit 2; }
done

work=$(mktemp -d)
chmod 0755 "$work"
pids=()
as_pg=()
[[ $(id -u) == 0 ]] && as_pg=(runuser -u postgres --)
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [[ -f $work/pg/data/postmaster.pid ]]; then
    "${as_pg[@]}" "$pgbin/pg_ctl" -D "$work/pg/data" -m fast -w -t 30 stop >/dev/null 2>&1 || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
wait_http() {
  for _ in $(seq 400); do
    [[ $(curl -s -o /dev/null -w '%{http_code}' "$1" || true) == 200 ]] && return 0
    sleep 0.05
  done
  echo "postgres_bench: $1 did not answer 200" >&2
  return 1
}

# ---- PostgreSQL -----------------------------------------------------------------------------
pg_port=$(free_port)
mkdir -p "$work/pg"
[[ ${#as_pg[@]} -gt 0 ]] && chown postgres "$work/pg"
printf '%s\n' "bench-$(od -An -N8 -tx8 /dev/urandom | tr -d ' ')" >"$work/pg/pw"
chmod 0644 "$work/pg/pw"
"${as_pg[@]}" "$pgbin/initdb" -D "$work/pg/data" -U magcal --pwfile="$work/pg/pw" -A scram-sha-256 \
  >"$work/pg/initdb.log" 2>&1
"${as_pg[@]}" "$pgbin/pg_ctl" -D "$work/pg/data" -l "$work/pg/server.log" -w -t 60 \
  -o "-c listen_addresses=127.0.0.1 -c port=$pg_port -c unix_socket_directories=$work/pg" start \
  >/dev/null
PGPASSWORD=$(cat "$work/pg/pw")
export PGPASSWORD
pg_db() { echo "postgresql://magcal@127.0.0.1:$pg_port/$1"; }
createdb_() { "$pgbin/createdb" -h 127.0.0.1 -p "$pg_port" -U magcal "$1"; }

# start_server DB: a server on DB; sets $port and appends to pids.
start_server() {
  rm -f "$work/port"
  "$server_bin" --listen 127.0.0.1:0 --port-file "$work/port" --db "$1" >>"$work/server.log" 2>&1 &
  pids+=($!)
  for _ in $(seq 400); do [[ -s $work/port ]] && break; sleep 0.05; done
  port=$(cat "$work/port")
  wait_http "http://127.0.0.1:$port/readyz"
}
stop_servers() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}

echo "machine: $(nproc) cores, $(awk '/model name/ {$1=$2=$3=""; print; exit}' /proc/cpuinfo | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
"$make_body" json "$work/body.json" 2>/dev/null
echo "body: JSON $(stat -c %s "$work/body.json") bytes (one repetition)"

if [[ $steps == *1* ]]; then
# ---- 1. POST ------------------------------------------------------------------------------------
printf '\n%-11s %-4s %7s %9s\n' store run status "time (s)"
n=0
for store in sqlite postgresql; do
  for run in $(seq "$repeats"); do
    n=$((n + 1))
    if [[ $store == sqlite ]]; then
      db=$work/post-$n.db
    else
      createdb_ "post$n"
      db=$(pg_db "post$n")
    fi
    start_server "$db"
    read -r code secs < <(curl -s -o "$work/answer.json" -w '%{http_code} %{time_total}\n' \
      -H 'Content-Type: application/json' --data-binary @"$work/body.json" \
      "http://127.0.0.1:$port/v1/sensors/BENCH-$n/calibrations")
    stop_servers
    [[ $code == 201 ]] || { echo "postgres_bench: POST answered $code: $(head -c 300 "$work/answer.json")" >&2; exit 1; }
    printf '%-11s %-4s %7s %9.3f\n' "$store" "$run" "$code" "$secs"
  done
done

fi

if [[ $steps == *[23]* ]]; then
# ---- 2. and 3. GET -------------------------------------------------------------------------------
measure() {  # measure LABEL URL
  local out
  out=$(wrk -t1 -c16 -d"${seconds}s" --latency "$2")
  printf '%-34s %12s %10s %10s %8s\n' "$1" "$(awk '/^Requests\/sec:/ {print $2}' <<<"$out")" \
    "$(awk '$1 == "50%" {print $2}' <<<"$out")" "$(awk '$1 == "99%" {print $2}' <<<"$out")" \
    "$(awk '/Non-2xx/ {print $NF}' <<<"$out" | grep . || echo 0)"
}
seed_parameters() {  # seed_parameters PORT: one stored calibration of BENCH-GET
  local code
  code=$(curl -s -o /dev/null -w '%{http_code}' -H 'Content-Type: application/json' \
    --data-binary @"$work/body.json" "http://127.0.0.1:$1/v1/sensors/BENCH-GET/calibrations")
  [[ $code == 201 ]] || { echo "postgres_bench: seeding answered $code" >&2; exit 1; }
}
path=/v1/sensors/BENCH-GET/parameters
printf '\n%-34s %12s %10s %10s %8s\n' "GET $path" "requests/s" p50 p99 non-2xx
start_server "$work/get.db"
seed_parameters "$port"
measure "SQLite, direct" "http://127.0.0.1:$port$path"
stop_servers
createdb_ getdb
start_server "$(pg_db getdb)"
seed_parameters "$port"
measure "PostgreSQL, direct" "http://127.0.0.1:$port$path"
upstreams=("127.0.0.1:$port")
nginx_run() {  # nginx_run LABEL: nginx with deploy/nginx's config in front of ${upstreams[@]}
  local dir=$work/nginx-${#upstreams[@]} nport servers=""
  nport=$(free_port)
  for u in "${upstreams[@]}"; do servers+="    server $u max_fails=0;\n"; done
  mkdir -p "$dir/site"
  sed -e 's|^user www-data;||' -e "s|pid /tmp/nginx.pid;|pid $dir/nginx.pid;|" \
    -e "s|error_log stderr warn;|error_log $dir/error.log warn;|" \
    -e 's|worker_processes auto;|worker_processes 1;|' \
    -e "s|access_log /dev/stdout magcal_json;|access_log $dir/access.log magcal_json;|" \
    -e "s|/tmp/nginx-|$dir/tmp-|g" -e "s|^    server magcal:8080 max_fails=0;|$servers|" \
    -e "s|/etc/nginx/magcal.d/\*.conf|$dir/site/http.conf|" -e 's|rate=[0-9]*r/s|rate=100000r/s|g' \
    "$src/deploy/nginx/nginx.conf" >"$dir/nginx.conf"
  grep -q "server ${upstreams[0]}" "$dir/nginx.conf" || { echo "postgres_bench: upstream not rewritten" >&2; exit 1; }
  sed -e "s|listen 8080 default_server;|listen 127.0.0.1:$nport default_server;|" \
    -e 's|listen \[::\]:8080 default_server;||' \
    -e "s|/etc/nginx/magcal-locations.inc|$dir/site/locations.inc|" \
    "$src/deploy/nginx/magcal.d/http.conf" >"$dir/site/http.conf"
  cp "$src/deploy/nginx/magcal-locations.inc" "$dir/site/locations.inc"
  /usr/sbin/nginx -p "$dir" -c "$dir/nginx.conf" -g 'daemon off;' 2>>"$dir/error.log" &
  local npid=$!
  wait_http "http://127.0.0.1:$nport$path"
  measure "$1" "http://127.0.0.1:$nport$path"
  kill -QUIT "$npid" || true
  wait "$npid" 2>/dev/null || true
}
nginx_run "PostgreSQL, nginx, 1 replica"
for _ in 1 2; do
  start_server "$(pg_db getdb)"
  upstreams+=("127.0.0.1:$port")
done
nginx_run "PostgreSQL, nginx, 3 replicas"
stop_servers
fi

[[ $steps == *4* ]] || exit 0
# ---- 4. Stations ---------------------------------------------------------------------------------
# The histories are seeded by a first, short run; then the tables are vacuumed and analysed
# as autovacuum does after that many inserts (autovacuum_vacuum_insert_threshold), so that the
# measured run plans and reads as a long-running database would, not a just-filled one.
createdb_ stations
MAGCAL_BENCH_POSTGRES=$(pg_db stations) "$build/tests/benchmarks/station_benchmark" \
  --benchmark_filter='BM_LoadStation/' --benchmark_min_time=0.01 >/dev/null
"$pgbin/vacuumdb" -h 127.0.0.1 -p "$pg_port" -U magcal --analyze --quiet stations
printf '\nstation_benchmark on PostgreSQL (11 000 runs seeded, vacuumed and analysed):\n'
MAGCAL_BENCH_POSTGRES=$(pg_db stations) "$build/tests/benchmarks/station_benchmark" \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
