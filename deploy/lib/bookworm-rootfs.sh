# Sourced by deploy/container-smoke.sh, deploy/package-check.sh, deploy/ci-prepare.sh and
# deploy/clean-machine-check.sh.
# A minimal Debian 12 root filesystem made by debootstrap, cached as a tarball
# outside the repository so that only the first run on a machine pays for it
# (about a minute and 60 MB of downloads).

MAGCAL_DEBIAN_MIRROR=${MAGCAL_DEBIAN_MIRROR:-http://deb.debian.org/debian}

# magcal_install_missing PKG...: apt-get installs those of PKG that are missing.
magcal_install_missing() {
  local p missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [[ ${#missing[@]} -eq 0 ]] && return 0
  echo "== installing ${missing[*]}" >&2
  DEBIAN_FRONTEND=noninteractive apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# magcal_bookworm_tarball CACHE_DIR: prints the path of CACHE_DIR/bookworm-minbase.tar,
# making it first if it is missing. The tree gets the same apt sources as Debian's
# official bookworm-slim image (main, updates and security), no .deb cache and no
# package lists, so that it stands in for that image.
magcal_bookworm_tarball() {
  local cache=$1
  local tarball=$cache/bookworm-minbase.tar
  if [[ -s $tarball ]]; then
    echo "$tarball"
    return 0
  fi
  magcal_install_missing debootstrap >&2
  mkdir -p "$cache"
  local tree
  tree=$(mktemp -d "$cache/rootfs.XXXXXX")
  echo "== debootstrap --variant=minbase bookworm (cached in $tarball afterwards)" >&2
  if ! debootstrap --variant=minbase bookworm "$tree" "$MAGCAL_DEBIAN_MIRROR" >"$cache/debootstrap.log" 2>&1; then
    tail -n 20 "$cache/debootstrap.log" >&2
    rm -rf --one-file-system "$tree"
    echo "debootstrap failed; the log is $cache/debootstrap.log" >&2
    return 1
  fi
  rm -f "$tree/etc/apt/sources.list"
  cat >"$tree/etc/apt/sources.list.d/debian.sources" <<SOURCES
Types: deb
URIs: $MAGCAL_DEBIAN_MIRROR
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${MAGCAL_DEBIAN_MIRROR%/debian}/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SOURCES
  rm -f "$tree"/var/cache/apt/archives/*.deb "$tree"/var/cache/apt/*.bin
  rm -rf "$tree"/var/lib/apt/lists/*
  # apt downloads as _apt into lists/partial; recreate it as apt itself would.
  local apt_uid
  apt_uid=$(awk -F: '$1 == "_apt" { print $3 }' "$tree/etc/passwd")
  install -d -m 0700 -o "${apt_uid:-0}" -g 0 "$tree/var/lib/apt/lists/partial"
  tar -C "$tree" -cf "$tarball.tmp.$$" .
  mv "$tarball.tmp.$$" "$tarball"
  rm -rf --one-file-system "$tree"
  echo "$tarball"
}

# magcal_podman_base_image CACHE_DIR NAME: podman's image NAME (debian:bookworm-slim, which
# deploy/Dockerfile starts from: there is no registry here) from the minbase tarball, unless
# podman has it already.
magcal_podman_base_image() {
  local cache=$1 name=$2 tarball
  if podman image exists "$name"; then
    echo "== base image $name present" >&2
    return 0
  fi
  tarball=$(magcal_bookworm_tarball "$cache") || return 1
  echo "== importing $tarball as $name" >&2
  podman import --quiet - "$name" <"$tarball" >/dev/null
}

# magcal_bookworm_cxx_tarball CACHE_DIR: prints the path of CACHE_DIR/bookworm-minbase-cxx.tar,
# making it first if it is missing: the minbase tree of magcal_bookworm_tarball with a C++
# consumer's build tools (cmake, g++, make, pkg-config) installed from Debian, and nothing of
# magcal (deploy/package-check.sh builds tests/consumer in it).
magcal_bookworm_cxx_tarball() {
  local cache=$1
  local tarball=$cache/bookworm-minbase-cxx.tar base tools
  if [[ -s $tarball ]]; then
    echo "$tarball"
    return 0
  fi
  base=$(magcal_bookworm_tarball "$cache") || return 1
  tools=$(mktemp -d /var/tmp/magcal-tools.XXXXXX)
  echo "== making $tarball (minbase + cmake g++ make pkg-config)" >&2
  tar -C "$tools" -xf "$base"
  chmod 0755 "$tools"
  cp /etc/resolv.conf "$tools/etc/resolv.conf"
  if ! chroot "$tools" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
    sh -c 'apt-get update -qq && apt-get install -y -qq --no-install-recommends cmake g++ make pkg-config >/dev/null &&
           apt-get clean && rm -rf /var/lib/apt/lists/* && install -d -m 0700 -o _apt -g root /var/lib/apt/lists/partial'; then
    rm -rf --one-file-system "$tools"
    echo "could not install the build tools into $tools" >&2
    return 1
  fi
  tar -C "$tools" -cf "$tarball.tmp.$$" .
  mv "$tarball.tmp.$$" "$tarball"
  rm -rf --one-file-system "$tools"
  echo "$tarball"
}

# magcal_rootfs_remove NAME ROOT KEEP MOUNT...: the end of a check that ran in a chroot
# at ROOT. Kills every process still running inside it (found by its root directory,
# never by name), unmounts MOUNT... (lazily), then deletes ROOT unless KEEP is 1 or a
# mount is still there (a bind-mounted host folder must never be deleted through it).
magcal_rootfs_remove() {
  local name=$1 root=$2 keep=$3 p m
  shift 3
  for p in /proc/[0-9]*; do
    [[ $(readlink "$p/root" 2>/dev/null) == "$root" ]] && kill -KILL "${p#/proc/}" 2>/dev/null
  done
  for m in "$@"; do
    mountpoint -q "$m" && umount -R -l "$m"
  done
  if [[ $keep == 1 ]]; then
    echo "$name: kept $root" >&2
  elif findmnt -R -n -o TARGET | grep -q "^$root"; then
    echo "$name: mounts remain under $root; not deleting it" >&2
  else
    rm -rf --one-file-system "$root"
  fi
}
