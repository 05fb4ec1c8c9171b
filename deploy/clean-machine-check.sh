#!/usr/bin/env bash
# Checks that the README's two commands work as written on a clean Debian 12 root
# filesystem: a debootstrap --variant=minbase bookworm tree (cached, see
# deploy/lib/bookworm-rootfs.sh), the repository's HEAD copied in with git archive,
# then, inside `chroot` as root from the repository's top folder:
#   1. deploy/start.sh  in the background (it installs, builds and listens on
#      127.0.0.1:8080, so that port must be free on this machine: the chroot shares
#      the host's network, which the install step needs), then
#      `magcal-server healthcheck`, GET /readyz and GET /v1/field over bash's
#      /dev/tcp (minbase has no curl), then SIGTERM and a clean exit;
#   2. deploy/test.sh   (installs what is missing, builds, runs every test).
# start.sh goes first: on the untouched tree it is the one that installs the packages
# (test.sh then finds them present, as on a machine where both commands are typed).
# Exits non-zero on any failure. Not part of CI: it downloads and builds everything
# from scratch, three builds (start.sh's Release server, test.sh's plain and ASan
# suites): about 40-60 minutes on 2 cores. Run as root.
#
#   deploy/clean-machine-check.sh                   # both commands exactly as written
#   MAGCAL_CLEAN_QUICK=1 deploy/clean-machine-check.sh  # test.sh without its ASan suite
#   MAGCAL_CLEAN_WORKTREE=1 ...                     # copy the work tree instead of HEAD
#   MAGCAL_CLEAN_KEEP=1 ...                         # keep the tree for a look
set -euo pipefail
cd "$(dirname "$0")/.."
source deploy/lib/bookworm-rootfs.sh

[[ $(id -u) -eq 0 ]] || { echo "clean-machine-check: run as root (chroot, mount)" >&2; exit 1; }
cache=${MAGCAL_SMOKE_CACHE:-/var/cache/magcal-smoke}
t0=$SECONDS
root=""
log() { echo "== clean-machine-check [$((SECONDS - t0))s]: $*"; }
fail() { echo "clean-machine-check: FAIL: $*" >&2; exit 1; }

cleanup() {
  local rc=$?
  set +e
  [[ -n $root ]] && magcal_rootfs_remove clean-machine-check "$root" "${MAGCAL_CLEAN_KEEP:-0}" "$root/dev" "$root/proc"
  exit "$rc"
}
trap cleanup EXIT

magcal_install_missing debootstrap git iproute2 util-linux
tarball=$(magcal_bookworm_tarball "$cache")
root=$(mktemp -d /var/tmp/magcal-clean.XXXXXX)
chmod 0755 "$root"   # mktemp makes it 0700: "/" must be readable by _apt and others
log "unpacking $tarball into $root"
tar -C "$root" -xf "$tarball"
cp /etc/resolv.conf "$root/etc/resolv.conf"
mount -t proc proc "$root/proc"
mount --rbind /dev "$root/dev"
mount --make-rslave "$root/dev"

if [[ ${MAGCAL_CLEAN_WORKTREE:-0} == 1 ]]; then
  log "copying the work tree (without build/ and var/)"
  mkdir -p "$root/root/magcal"
  tar -C . --exclude=./build --exclude=./var --exclude=./.git -cf - . | tar -C "$root/root/magcal" -xf -
else
  log "copying HEAD ($(git rev-parse --short HEAD)) with git archive"
  mkdir -p "$root/root/magcal"
  git archive --format=tar HEAD | tar -C "$root/root/magcal" -xf -
fi

# A login-like root environment: nothing from this shell leaks into the chroot.
in_chroot() {
  chroot "$root" /usr/bin/env -i HOME=/root TERM=dumb LANG=C.UTF-8 \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$@"
}

# The start check runs inside the chroot, on the host's network (apt needs it).
[[ -z $(ss -Hltn 'sport = :8080') ]] || fail "port 8080 is in use on this machine; deploy/start.sh needs it"
cat >"$root/root/check-start.sh" <<'INNER'
#!/bin/bash
# Runs deploy/start.sh as the README says, waits for it, asks it, stops it.
set -u
cd /root/magcal
deploy/start.sh >/root/start.log 2>&1 &
pid=$!
echo "$pid" >/root/start.pid
http_get() {  # PATH: prints the whole HTTP/1.0 answer
  exec 3<>/dev/tcp/127.0.0.1/8080 || return 1
  printf 'GET %s HTTP/1.0\r\nHost: 127.0.0.1:8080\r\n\r\n' "$1" >&3
  cat <&3
  exec 3<&-
}
ready=""
# start.sh builds first: 90 minutes, for a 2-core machine that others share.
while [ "$SECONDS" -lt "${MAGCAL_CLEAN_START_TIMEOUT:-5400}" ]; do
  kill -0 "$pid" 2>/dev/null || { echo "start.sh exited early:"; tail -n 40 /root/start.log; exit 1; }
  if http_get /readyz 2>/dev/null | head -n 1 | grep -q ' 200 '; then ready=1; break; fi
  sleep 2
done
[ -n "$ready" ] || { echo "/readyz did not answer 200 within ${SECONDS}s"; tail -n 40 /root/start.log; exit 1; }
echo "start.sh: ready after ${SECONDS}s"
build/release/server/magcal-server healthcheck || { echo "magcal-server healthcheck failed"; exit 1; }
echo "magcal-server healthcheck: ok"
answer=$(http_get '/v1/field?latitude_deg=30.67&longitude_deg=104.06&altitude_m=500&date=2020-01-01')
echo "$answer" | head -n 1
echo "$answer" | head -n 1 | grep -q ' 200 ' || { echo "$answer"; exit 1; }
echo "$answer" | grep -q '"total_nT"' || { echo "no total_nT in: $answer"; exit 1; }
echo "$answer" | tail -n 1
kill -TERM "$pid"
wait "$pid"
rc=$?
echo "server exit status after SIGTERM: $rc"
rm -f /root/start.pid
[ "$rc" -eq 0 ] || exit 1
[ -s var/magcal.db ] || { echo "no var/magcal.db"; exit 1; }
echo "var/magcal.db: $(stat -c %s var/magcal.db) bytes"
INNER
chmod +x "$root/root/check-start.sh"
log "deploy/start.sh inside the chroot, then healthcheck, /readyz, /v1/field"
start_start=$SECONDS
if ! in_chroot /root/check-start.sh >"$cache/clean-start.log" 2>&1; then
  cat "$cache/clean-start.log" >&2
  fail "deploy/start.sh check failed in the clean chroot"
fi
sed 's/^/   /' "$cache/clean-start.log"
start_s=$((SECONDS - start_start))
log "deploy/start.sh check passed in ${start_s}s"
sanitize=1
[[ ${MAGCAL_CLEAN_QUICK:-0} == 1 ]] && sanitize=0
log "deploy/test.sh (MAGCAL_TEST_SANITIZE=$sanitize) inside the chroot"
test_start=$SECONDS
if ! in_chroot MAGCAL_TEST_SANITIZE=$sanitize /bin/bash -c 'cd /root/magcal && deploy/test.sh' \
    >"$cache/clean-test.log" 2>&1; then
  tail -n 60 "$cache/clean-test.log" >&2
  fail "deploy/test.sh failed in the clean chroot (full log: $cache/clean-test.log)"
fi
test_s=$((SECONDS - test_start))
grep -E 'tests passed|tests failed|suite passed' "$cache/clean-test.log" | sed 's/^/   /'
log "deploy/test.sh passed in ${test_s}s"

echo "clean-machine-check: test.sh ${test_s}s, start.sh ${start_s}s, total $((SECONDS - t0))s"
echo "clean-machine-check: 2 passed, 0 failed"
