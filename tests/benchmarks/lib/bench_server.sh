# Sourced by the HTTP benchmark scripts (http_bench.sh, compare.sh, growth.sh, post_steps.sh):
# a fresh magcal-server on a free loopback port with a temporary database of its own, and its
# memory figures. The script sets `server_bin`, `work` (its temporary folder) and `bench_name`
# (for messages) before calling:
#   start_server [ARGS...]   starts "$server_bin" with ARGS; sets pid and base; waits for /readyz
#   stop_server              SIGTERM, and waits
#   kib FIELD                a /proc/PID/status figure of the server in KiB (VmRSS, VmHWM)
#   post_calibration FORMAT FILE SERIAL
#                            POSTs FILE, the run of magcal-http-make-body as json, csv, json.gz
#                            or csv.gz (its media type and Content-Encoding from FORMAT; a CSV
#                            body's site as query parameters, method auto) for SERIAL; prints
#                            "HTTP_STATUS SECONDS"; the answer is in $work/answer.json
#   server_steps             the steps_ms of the server log's last submission, as k:v,...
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

# The site of magcal-http-make-body's run, for a CSV body (which carries none of its own).
bench_site='latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01&model=igrf13&method=auto'

post_calibration() {
  local format=$1 file=$2 serial=$3 type=application/json suffix="" enc=()
  [[ $format == csv* ]] && type=text/csv suffix="?$bench_site"
  [[ $format == *.gz ]] && enc=(-H 'Content-Encoding: gzip')
  curl -s -o "$work/answer.json" -w '%{http_code} %{time_total}\n' -H "Content-Type: $type" \
    "${enc[@]}" --data-binary @"$file" "$base/v1/sensors/$serial/calibrations$suffix"
}

server_steps() {
  grep -o '"steps_ms":{[^}]*}' "$work/server.log" | tail -n 1 | sed 's/"steps_ms"://; s/"//g' || true
}
