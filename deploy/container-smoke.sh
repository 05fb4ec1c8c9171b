#!/usr/bin/env bash
# Builds the magcal container image (deploy/Dockerfile) with podman and runs the
# server inside it with buildah, the way this machine allows (no Docker engine,
# no registry; `podman run` cannot create cgroups here, `buildah run` with chroot
# isolation can). Checks, and exits non-zero on the first failure:
#   - the image builds, and its server finds every shared library it needs;
#   - the image holds no compiler, assembler or linker;
#   - the server starts through the image's own ENTRYPOINT as a non-root user,
#     creates its first admin key on the empty volume, and answers /readyz;
#   - the image's HEALTHCHECK command succeeds against it;
#   - API keys work: no key is 401, a station key made with `keys create`
#     against the live volume can POST a calibration, and GET parameters returns it;
#   - SIGTERM to PID 1 (tini) stops the server cleanly within 20 s;
#   - nothing was written outside the volume and /tmp (read-only root friendly).
# Run as root. Installs podman, buildah and debootstrap if missing. The Debian base
# image is made once with debootstrap and imported as debian:bookworm-slim (there
# is no registry here); the tarball is cached in $MAGCAL_SMOKE_CACHE.
#
#   deploy/container-smoke.sh          # build and check
#   MAGCAL_SMOKE_KEEP=1 deploy/...     # keep the container and volume for a look
#   MAGCAL_SMOKE_SKIP_BUILD=1 MAGCAL_SMOKE_IMAGE=localhost/magcal:dev deploy/...
#                                      # check an image built before, without rebuilding
#   MAGCAL_SMOKE_SERVER_BUILD=build/plain deploy/...
#                                      # the image's server is that build tree's, not compiled
#                                      # again (the Dockerfile's "prebuilt" flavour; .ci/run)
set -euo pipefail
cd "$(dirname "$0")/.."
source deploy/lib/bookworm-rootfs.sh
source deploy/lib/ci-stage.sh
source deploy/lib/ccache.sh
source deploy/lib/image-input.sh

cache=${MAGCAL_SMOKE_CACHE:-/var/cache/magcal-smoke}
image=${MAGCAL_SMOKE_IMAGE:-localhost/magcal:smoke}
base=docker.io/library/debian:bookworm-slim
t0=$SECONDS
ctr=""
server_pid=""
run_pid=""
work=""
context=""

checks=0
log() { echo "== container-smoke [$((SECONDS - t0))s]: $*"; }
ok() { checks=$((checks + 1)); log "ok: $*"; }
fail() {
  echo "container-smoke: FAIL: $*" >&2
  if [[ -n $work && -s $work/server.log ]]; then
    echo "---- server output (last 40 lines)" >&2
    tail -n 40 "$work/server.log" >&2
  fi
  exit 1
}

cleanup() {
  local rc=$?
  set +e
  if [[ -n $server_pid ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null
    for _ in $(seq 50); do kill -0 "$server_pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$server_pid" 2>/dev/null
  fi
  if [[ -n $run_pid ]]; then
    kill -TERM "$run_pid" 2>/dev/null
    wait "$run_pid" 2>/dev/null
  fi
  if [[ ${MAGCAL_SMOKE_KEEP:-0} == 1 ]]; then
    echo "container-smoke: kept container $ctr and work dir $work" >&2
  else
    [[ -n $ctr ]] && buildah rm "$ctr" >/dev/null 2>&1
    [[ -n $work ]] && rm -rf --one-file-system "$work"
    [[ -n $context ]] && rm -rf --one-file-system "$context"
  fi
  exit "$rc"
}
trap cleanup EXIT

# wait_ready WHAT LOG: until /readyz answers 200 (at most 60 s) while the container runs.
wait_ready() {
  local _
  for _ in $(seq 300); do
    if ! kill -0 "$run_pid" 2>/dev/null; then
      tail -n 40 "$2" >&2
      fail "the container exited before it was ready ($1)"
    fi
    [[ $(curl -s -o /dev/null -w '%{http_code}' "$base_url/readyz") == 200 ]] && return 0
    sleep 0.2
  done
  fail "/readyz did not answer 200 within 60 s ($1)"
}

# stop_container WHAT: SIGTERM to tini (PID 1), the server gone within 20 s, exit status 0.
stop_container() {
  local _ parent_pid rc stopped=""
  parent_pid=$(awk '/^PPid:/ {print $2}' "/proc/$server_pid/status")
  log "sending SIGTERM to tini (pid $parent_pid), $1"
  kill -TERM "$parent_pid"
  for _ in $(seq 200); do
    if ! kill -0 "$server_pid" 2>/dev/null; then stopped=1; break; fi
    sleep 0.1
  done
  [[ -n $stopped ]] || fail "magcal-server did not stop within 20 s of SIGTERM ($1)"
  set +e
  wait "$run_pid"
  rc=$?
  set -e
  run_pid=""
  server_pid=""
  [[ $rc -eq 0 ]] || fail "the container exited with status $rc after SIGTERM, not 0 ($1)"
}

# listening_pid: the process listening on $port.
listening_pid() { ss -Hltnp "sport = :$port" | grep -o 'pid=[0-9]*' | head -n1 | cut -d= -f2; }

[[ $(id -u) -eq 0 ]] || fail "run as root (podman and buildah need it here)"

# ---- tools and base image ----------------------------------------------------------------
magcal_install_missing podman buildah debootstrap curl iproute2
magcal_podman_base_image "$cache" "$base" || fail "could not make the base image $base"

# ---- build ---------------------------------------------------------------------------------
build_start=$SECONDS
if [[ ${MAGCAL_SMOKE_SKIP_BUILD:-0} == 1 ]]; then
  log "MAGCAL_SMOKE_SKIP_BUILD=1: checking the existing $image"
  podman image exists "$image" || fail "no image $image to check"
else
  # --format docker: the OCI image format has no HEALTHCHECK, podman would drop it.
  if [[ -n ${MAGCAL_SMOKE_SERVER_BUILD:-} ]]; then
    # The prebuilt flavour: a context of its own with the server of that build tree.
    log "building $image from deploy/Dockerfile with the server of $MAGCAL_SMOKE_SERVER_BUILD (log: $cache/build.log)"
    context=$(mktemp -d /tmp/magcal-image-input.XXXXXX)
    magcal_image_input "$MAGCAL_SMOKE_SERVER_BUILD" "$context" || fail "staging the prebuilt server failed"
    flavour=(--target runtime-prebuilt "$context")
  else
    log "building $image from deploy/Dockerfile (log: $cache/build.log)"
    # --jobs 2: the runtime stage's apt-get runs while the build stage compiles.
    # The machine's compiler cache (deploy/lib/ci-stage.sh: /var/cache/magcal/ccache), kept
    # between runs: the image's own objects from the previous image build are hits (the
    # host's rarely are: the image's system headers are newer, docs/operations.md §8).
    magcal_ccache_env
    flavour=(--jobs 2 -v "$CCACHE_DIR:/ccache" --build-arg MAGCAL_CCACHE_DIR=/ccache .)
  fi
  if ! podman build --isolation=chroot --network=host --pull=never --format docker \
      -f deploy/Dockerfile -t "$image" "${flavour[@]}" >"$cache/build.log" 2>&1; then
    tail -n 40 "$cache/build.log" >&2
    fail "podman build failed (full log: $cache/build.log)"
  fi
fi
build_s=$((SECONDS - build_start))
stage_record image-build "$build_s"
grep -E '^ *(Hits|Misses|cache hit|cache miss|Cacheable calls)' "$cache/build.log" | sed 's/^/   ccache: /' || true
size=$(podman image inspect --format '{{.Size}}' "$image")
log "built in ${build_s}s, image size $((size / 1000000)) MB"

work=$(mktemp -d /tmp/magcal-smoke.XXXXXX)
ctr=$(buildah from --pull=never --name "magcal-smoke-$$" "$image")
# The image declares VOLUME /var/lib/magcal. Every run here binds $volume there; a run with a
# second -v (the key-file start) sometimes got buildah's anonymous volume over the bind
# instead (seen in /proc/PID/mountinfo: .../buildah-volumes/..., a fresh empty database,
# the first start's calibration 404). The working container drops the declaration; the
# image keeps it.
buildah config --volume /var/lib/magcal- "$ctr"
mnt=$(buildah mount "$ctr")
user=$(podman image inspect --format '{{.Config.User}}' "$image")
uid=${user%%:*}
[[ $uid =~ ^[0-9]+$ && $uid -ne 0 ]] || fail "the image's USER is '$user', not a numeric non-root uid"

# ---- static checks of the image ------------------------------------------------------------
log "checking the image holds no compiler"
compilers=$(find "$mnt/usr/bin" "$mnt/usr/local/bin" "$mnt/usr/lib" "$mnt/usr/libexec" \
  \( -name 'gcc*' -o -name 'g++*' -o -name 'cc' -o -name 'c++' -o -name 'cpp' -o -name 'cpp-*' \
     -o -name 'clang*' -o -name 'cc1*' -o -name 'ld' -o -name 'ld.bfd' -o -name 'ld.gold' \
     -o -name 'as' -o -name 'x86_64-linux-gnu-*' -o -name 'cmake' -o -name 'make' \) \
  \( -type f -o -type l \) 2>/dev/null | sed "s|^$mnt||" || true)
[[ -z $compilers ]] || fail "the image holds build tools: $compilers"
[[ ! -d $mnt/usr/include/c++ ]] || fail "the image holds C++ headers (/usr/include/c++)"
ok "no compiler, linker, make or C++ headers in the image"

log "checking the server's shared libraries resolve"
ldd_out=$(buildah run --isolation chroot "$ctr" -- ldd /usr/local/bin/magcal-server)
if grep -q 'not found' <<<"$ldd_out"; then
  fail "missing shared libraries in the runtime image: $(grep 'not found' <<<"$ldd_out" | tr -s ' \t\n' ' ')"
fi
ok "every shared library of magcal-server resolves ($(grep -c '=>' <<<"$ldd_out") libraries)"

# ---- start the server through the image's entrypoint --------------------------------------
volume=$work/volume
install -d -o "$uid" -g "$uid" -m 0750 "$volume"
port=""
for _ in $(seq 50); do
  p=$((20000 + RANDOM % 40000))
  if [[ -z $(ss -Hltn "sport = :$p") ]]; then port=$p; break; fi
done
[[ -n $port ]] || fail "no free loopback port found"
# The image's own ENTRYPOINT and CMD, exactly as a container engine would start them.
mapfile -t entrypoint < <(podman image inspect --format '{{range .Config.Entrypoint}}{{println .}}{{end}}' "$image" | sed '/^$/d')
mapfile -t command < <(podman image inspect --format '{{range .Config.Cmd}}{{println .}}{{end}}' "$image" | sed '/^$/d')
[[ ${#entrypoint[@]} -gt 0 ]] || fail "the image has no ENTRYPOINT"
touch "$work/stamp"
sleep 1  # so that any file the server writes is strictly newer than the stamp
log "starting ${entrypoint[*]} ${command[*]} on 127.0.0.1:$port"
# Loopback only: this machine's tests never listen beyond it. The image's default
# (0.0.0.0:8080) is what compose and Kubernetes use.
buildah run --isolation chroot -v "$volume:/var/lib/magcal" \
  -e MAGCAL_LISTEN="127.0.0.1:$port" -e TINI_SUBREAPER=1 \
  "$ctr" -- "${entrypoint[@]}" "${command[@]}" >"$work/server.log" 2>&1 &
run_pid=$!

base_url="http://127.0.0.1:$port"
wait_ready "first start" "$work/server.log"
ok "/readyz answers 200"

# The listening process: magcal-server, not root, a child of tini.
server_pid=$(listening_pid)
[[ -n $server_pid ]] || fail "cannot find the process listening on port $port"
comm=$(cat "/proc/$server_pid/comm")
[[ $comm == magcal-server ]] || fail "the listening process is '$comm', not magcal-server"
read -r _ ruid euid _ < <(grep '^Uid:' "/proc/$server_pid/status")
[[ $ruid -ne 0 && $euid -ne 0 ]] || fail "magcal-server runs as root (uid $ruid/$euid)"
[[ $ruid -eq $uid ]] || fail "magcal-server runs as uid $ruid, not the image's $uid"
parent=$(awk '/^PPid:/ {print $2}' "/proc/$server_pid/status")
[[ $(cat "/proc/$parent/comm") == tini ]] || fail "magcal-server's parent is $(cat "/proc/$parent/comm"), not tini"
ok "magcal-server (pid $server_pid) runs as uid $ruid under tini (pid $parent)"

log "checking the image's HEALTHCHECK"
mapfile -t health < <(podman image inspect --format '{{range .Config.Healthcheck.Test}}{{println .}}{{end}}' "$image" | sed '/^$/d')
[[ ${health[0]:-} == CMD ]] || fail "the image has no exec-form HEALTHCHECK (got '${health[*]:-}')"
buildah run --isolation chroot -e MAGCAL_LISTEN="127.0.0.1:$port" "$ctr" -- "${health[@]:1}" \
  || fail "the HEALTHCHECK command '${health[*]:1}' failed against a ready server"
ok "HEALTHCHECK ${health[*]:1} succeeds"

# ---- keys and the calibration round trip --------------------------------------------------
[[ -s $volume/bootstrap-admin.key ]] || fail "the entrypoint wrote no first admin key to the empty volume"
[[ $(stat -c %a "$volume/bootstrap-admin.key") == 600 ]] || fail "bootstrap-admin.key is not mode 0600"
field_url="$base_url/v1/field?latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01"
code=$(curl -s -o /dev/null -w '%{http_code}' "$field_url")
[[ $code == 401 ]] || fail "GET /v1/field without a key answered $code, not 401"

log "creating a station key with 'magcal-server keys create' against the live volume"
station_key=$(buildah run --isolation chroot -v "$volume:/var/lib/magcal" "$ctr" -- \
  magcal-server keys create --role station --label container-smoke | deploy/lib/key-token.sh) \
  || fail "magcal-server keys create --role station failed or printed no token"
code=$(curl -s -o "$work/field.json" -w '%{http_code}' -H "Authorization: Bearer $station_key" "$field_url")
[[ $code == 200 ]] || fail "GET /v1/field with the new station key answered $code: $(head -c 400 "$work/field.json")"
grep -q '"total_nT"' "$work/field.json" || fail "GET /v1/field has no total_nT: $(head -c 400 "$work/field.json")"
ok "GET /v1/field: 401 without a key, 200 with the station key"

awk -f deploy/lib/smoke-fixture.awk >"$work/body.json"
code=$(curl -s -o "$work/post.json" -w '%{http_code}' -X POST \
  -H "Authorization: Bearer $station_key" -H 'Content-Type: application/json' \
  --data-binary @"$work/body.json" "$base_url/v1/sensors/SMOKE-1/calibrations")
[[ $code == 201 ]] || fail "POST calibration answered $code: $(head -c 600 "$work/post.json")"
grep -q '"status" *: *"accepted"' "$work/post.json" \
  || fail "the calibration was not accepted: $(head -c 800 "$work/post.json")"
ok "POST /v1/sensors/SMOKE-1/calibrations: 201, accepted"

code=$(curl -s -o "$work/params.json" -w '%{http_code}' -H "Authorization: Bearer $station_key" \
  "$base_url/v1/sensors/SMOKE-1/parameters")
[[ $code == 200 ]] || fail "GET parameters answered $code: $(head -c 600 "$work/params.json")"
grep -q '"serial" *: *"SMOKE-1"' "$work/params.json" || fail "GET parameters names another serial"
grep -q '"compensation_matrix"' "$work/params.json" || fail "GET parameters has no compensation_matrix"
# The fitted gain of x (docs/spec/model.md section 11 truth: 4.07525 V/gauss = 4.07525e-05 V/nT).
m11=$(sed -n 's/.*"matrix" *: *\[ *\[ *\([-0-9.eE+]*\).*/\1/p' "$work/params.json")
awk -v m="$m11" 'BEGIN { exit !(m > 4.07e-5 && m < 4.08e-5) }' \
  || fail "GET parameters: matrix[0][0] = '$m11', not the simulated 4.075e-05 V/nT"
ok "GET /v1/sensors/SMOKE-1/parameters: 200, matrix[0][0] = $m11 V/nT"

# ---- stop with SIGTERM to PID 1 -------------------------------------------------------------
stop_container "first start"
ok "stopped cleanly (exit 0)"

# ---- keys from a mounted key file (a Kubernetes Secret) ----------------------------------
log "second start: keys imported from a mounted key file (MAGCAL_KEYS_FILE)"
reader_key=$(buildah run --isolation chroot "$ctr" -- magcal-server keys generate 2>/dev/null) \
  || fail "magcal-server keys generate failed"
install -d -m 0755 "$work/secret"
printf '# role token label\nreader %s smoke dashboard\n' "$reader_key" >"$work/secret/keys.txt"
chmod 0444 "$work/secret/keys.txt"
buildah run --isolation chroot -v "$volume:/var/lib/magcal" -v "$work/secret:/etc/magcal/keys:ro" \
  -e MAGCAL_LISTEN="127.0.0.1:$port" -e MAGCAL_KEYS_FILE=/etc/magcal/keys/keys.txt \
  -e TINI_SUBREAPER=1 "$ctr" -- "${entrypoint[@]}" "${command[@]}" >"$work/server2.log" 2>&1 &
run_pid=$!
wait_ready "second start" "$work/server2.log"
grep -q '1 added' "$work/server2.log" || fail "the entrypoint did not import the key file: $(head -c 600 "$work/server2.log")"
code=$(curl -s -o /dev/null -w '%{http_code}' -H "Authorization: Bearer $reader_key" \
  "$base_url/v1/sensors/SMOKE-1/parameters")
[[ $code == 200 ]] || fail "GET parameters with the imported reader key answered $code"
code=$(curl -s -o /dev/null -w '%{http_code}' -X POST -H "Authorization: Bearer $reader_key" \
  -H 'Content-Type: application/json' --data-binary @"$work/body.json" \
  "$base_url/v1/sensors/SMOKE-2/calibrations")
[[ $code == 403 ]] || fail "POST with the imported reader key answered $code, not 403"
server_pid=$(listening_pid)
stop_container "second start"
ok "a key file mounted at MAGCAL_KEYS_FILE is imported: its reader key reads (200), may not submit (403)"

# ---- read-only root friendliness -----------------------------------------------------------
# buildah itself writes /etc/hosts, /etc/resolv.conf and /etc/hostname for each run.
written=$(find "$mnt" -xdev \( -path "$mnt/proc" -o -path "$mnt/sys" -o -path "$mnt/dev" \
  -o -path "$mnt/run" -o -path "$mnt/tmp" -o -path "$mnt/var/lib/magcal" \) -prune \
  -o -newer "$work/stamp" ! -type d -print | sed "s|^$mnt||" \
  | grep -v -x -E '/etc/(hosts|resolv.conf|hostname)' || true)
[[ -z $written ]] || fail "the server wrote outside /var/lib/magcal and /tmp: $written"
[[ -s $volume/magcal.db ]] || fail "no database in the volume"
ok "nothing written outside the volume; the volume holds $(ls "$volume" | tr '\n' ' ')"

stage_record smoke $((SECONDS - t0 - build_s))
echo "container-smoke: build ${build_s}s, image $((size / 1000000)) MB, total $((SECONDS - t0))s"
echo "container-smoke: $checks passed, 0 failed"
