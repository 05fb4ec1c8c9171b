#!/usr/bin/env bash
# Measures a cold CI run on this machine: .ci/run in a fresh clone of HEAD with every cache
# the machine keeps between runs put out of the way — an empty compiler cache, an empty
# podman/buildah image store (no base image, no cached layer) and an empty debootstrap
# cache, so that the base image is made again. What it cannot undo: the Debian packages
# already installed (a fresh machine also installs them; deploy/clean-machine-check.sh
# measures that part in a chroot). Prints .ci/run's stage table; the caches of the
# machine itself are left as they were. Run as root.
#   deploy/ci-cold-run.sh            # cold
#   MAGCAL_CI_WARM=1 deploy/ci-cold-run.sh   # the same fresh clone, with the machine's caches (warm)
set -euo pipefail
cd "$(dirname "$0")/.."
top=$PWD
tmp=$(mktemp -d /tmp/magcal-ci-run.XXXXXX)
cleanup() {
  if [[ -n ${CONTAINERS_STORAGE_CONF:-} ]]; then podman system reset --force >/dev/null 2>&1 || true; fi
  rm -rf --one-file-system "$tmp"
}
trap cleanup EXIT
git clone -q --no-hardlinks "$top" "$tmp/clone"
git -C "$tmp/clone" log -1 --format='ci-cold-run: commit %h %s'
if [[ ${MAGCAL_CI_WARM:-0} != 1 ]]; then
  mkdir -p "$tmp/ccache" "$tmp/smoke" "$tmp/storage" "$tmp/run"
  printf '[storage]\ndriver = "overlay"\ngraphroot = "%s"\nrunroot = "%s"\n' \
    "$tmp/storage" "$tmp/run" >"$tmp/storage.conf"
  export MAGCAL_CCACHE_DIR=$tmp/ccache MAGCAL_SMOKE_CACHE=$tmp/smoke CONTAINERS_STORAGE_CONF=$tmp/storage.conf
  echo "ci-cold-run: empty compiler cache, image store and debootstrap cache under $tmp"
fi
cd "$tmp/clone"
start=$SECONDS
CI=true bash .ci/run </dev/null
echo "ci-cold-run: .ci/run took $((SECONDS - start)) s (load average now $(cut -d' ' -f1-3 /proc/loadavg))"
