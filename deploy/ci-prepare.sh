#!/usr/bin/env bash
# What CI's later stages download, made ahead: .ci/run starts this in the background after
# the install stage, so that it waits on the network while the test builds use the cores.
#   - the minbase root filesystem (debootstrap) and the one with a consumer's build tools,
#     both cached as tarballs (deploy/lib/bookworm-rootfs.sh), for deploy/package-check.sh;
#   - the base image debian:bookworm-slim imported into podman, and the image's runtime-base
#     stage (its apt-get layer: the server's shared libraries and tini) built into podman's
#     layer cache, for deploy/container-smoke.sh, whose build then only adds the server.
# It installs nothing on the machine itself (so that it never holds apt's lock while another
# stage wants it): the install stage has put debootstrap, podman and buildah there first.
# Every product is made under a temporary name and renamed, so a stage that finds it finds it
# whole; .ci/run waits for this script before the first stage that needs any of it.
# Runs under nice -n 10: the compiles come first.
set -euo pipefail
cd "$(dirname "$0")/.."
source deploy/lib/bookworm-rootfs.sh

cache=${MAGCAL_SMOKE_CACHE:-/var/cache/magcal-smoke}
base=docker.io/library/debian:bookworm-slim
t0=$SECONDS
log() { echo "== ci-prepare [$((SECONDS - t0))s]: $*"; }

magcal_bookworm_cxx_tarball "$cache" >/dev/null
log "root filesystems ready in $cache"
magcal_podman_base_image "$cache" "$base"
context=$(mktemp -d /tmp/magcal-runtime-base.XXXXXX)
trap 'rm -rf --one-file-system "$context"' EXIT
install -D -m 0755 deploy/install-deps.sh "$context/deploy/install-deps.sh"
podman build --isolation=chroot --network=host --pull=never --format docker --target runtime-base \
  -f deploy/Dockerfile -t localhost/magcal:runtime-base "$context" >"$cache/runtime-base.log" 2>&1 ||
  { tail -n 30 "$cache/runtime-base.log" >&2; exit 1; }
log "image stage runtime-base built (log: $cache/runtime-base.log)"
