# Sourced by the HTTP benchmark scripts (http_bench.sh, compare.sh, growth.sh): a fresh
# magcal-server on a free loopback port with a temporary database of its own, and its memory
# figures. The script sets `server_bin`, `work` (its temporary folder) and `bench_name` (for
# messages) before calling:
#   start_server [ARGS...]   starts "$server_bin" with ARGS; sets pid and base; waits for /readyz
#   stop_server              SIGTERM, and waits
#   kib FIELD                a /proc/PID/status figure of the server in KiB (VmRSS, VmHWM)
pid=""

start_server() {
  rm -f "$work/port" "$work"/magcal.db*
  "$server_bin" --listen 127.0.0.1:0 --port-file "$work/port" --db "$work/magcal.db" "$@" \
    >>"$work/server.log" 2>&1 &
  pid=$!
  for _ in $(seq 300); do
    if [[ -s $work/port ]]; then
      base="http://127.0.0.1:$(cat "$work/port")"
      [[ $(curl -s -o /dev/null -w '%{http_code}' "$base/readyz") == 200 ]] && return 0
    fi
    sleep 0.05
  done
  echo "$bench_name: the server did not become ready" >&2
  tail -n 20 "$work/server.log" >&2
  exit 1
}

stop_server() {
  if [[ -n $pid ]]; then
    kill -TERM "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    pid=""
  fi
}

kib() { awk -v k="$1" '$1 == k ":" {print $2}' "/proc/$pid/status"; }
