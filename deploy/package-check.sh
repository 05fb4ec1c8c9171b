#!/usr/bin/env bash
# Checks the Debian packages as a factory's IT department would use them:
#   1. builds them on this machine (cmake -DCMAKE_INSTALL_PREFIX=/usr, ninja, cpack -G DEB;
#      the build tree and the shared compiler cache make a repeat run cheap);
#   2. installs all three with `apt-get install ./*.deb` into a fresh Debian 12 root
#      filesystem (debootstrap --variant=minbase, cached as a tarball: see
#      deploy/lib/bookworm-rootfs.sh; with cmake, g++, make and pkg-config added for the
#      consumer, cached as a second tarball), as root inside `chroot`, where apt resolves
#      their declared dependencies from Debian;
#   3. there: the magcal user, /var/lib/magcal and /etc/default/magcal exist; both
#      programs answer --version; the server is started with the unit's own ExecStart
#      line and /etc/default/magcal as its environment, as the user magcal (no systemd
#      in a chroot); GET /readyz and /livez answer; `magcal simulate` (installed) writes
#      a body that `magcal submit` POSTs; tests/consumer builds against the installed
#      libmagcal-client-dev with CMake (find_package, shared and static) and with
#      pkg-config (shared and static), and each consumer runs against the server;
#   4. SIGTERM stops the server cleanly; `apt-get purge` of the three packages leaves
#      /var/lib/magcal and its database in place.
# Exits non-zero on any failure. Run as root (chroot, mount). The chroot shares this
# machine's network (apt needs it); the server listens on a free loopback port.
#
#   deploy/package-check.sh                 # build, package, check
#   MAGCAL_PACKAGE_KEEP=1 ...               # keep the root filesystem for a look
#   MAGCAL_PACKAGE_BUILD=DIR ...            # build tree (default build/package)
# Downloads (.deb files of the dependencies, apt lists) are cached under
# $MAGCAL_SMOKE_CACHE (default /var/cache/magcal-smoke), so only the first run pays for them.
set -euo pipefail
cd "$(dirname "$0")/.."
source deploy/lib/bookworm-rootfs.sh
source deploy/lib/ccache.sh

[[ $(id -u) -eq 0 ]] || { echo "package-check: run as root (chroot, mount)" >&2; exit 1; }
cache=${MAGCAL_SMOKE_CACHE:-/var/cache/magcal-smoke}
build=${MAGCAL_PACKAGE_BUILD:-build/package}
t0=$SECONDS
root=""
log() { echo "== package-check [$((SECONDS - t0))s]: $*"; }
fail() { echo "package-check: FAIL: $*" >&2; exit 1; }

cleanup() {
  local rc=$?
  set +e
  [[ -n $root ]] && magcal_rootfs_remove package-check "$root" "${MAGCAL_PACKAGE_KEEP:-0}" "$root/var/cache/apt/archives" "$root/var/lib/apt/lists" "$root/dev" "$root/proc"
  exit "$rc"
}
trap cleanup EXIT

magcal_install_missing debootstrap iproute2 util-linux dpkg-dev file
bash deploy/install-deps.sh >/dev/null

# ---- 1. build the packages
# The machine's compiler cache, with the plain suite's flags: the objects are cache hits.
magcal_ccache_env
log "building in $build (RelWithDebInfo, -DCMAKE_INSTALL_PREFIX=/usr)"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGCAL_WERROR=ON \
  -DCMAKE_INSTALL_PREFIX=/usr -DMAGCAL_BUILD_TESTS=OFF -DMAGCAL_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j "${MAGCAL_JOBS:-2}" >"$build/build.log" 2>&1 ||
  { tail -n 40 "$build/build.log" >&2; fail "build failed ($build/build.log)"; }
rm -rf "$build/packages"
log "cpack -G DEB"
(cd "$build" && cpack -G DEB >cpack.log 2>&1) || { tail -n 40 "$build/cpack.log" >&2; fail "cpack failed"; }
mapfile -t debs < <(ls "$build"/packages/*.deb)
[[ ${#debs[@]} -eq 3 ]] || fail "expected 3 packages, got: ${debs[*]}"
for deb in "${debs[@]}"; do
  echo "   $(basename "$deb"): $(dpkg-deb -f "$deb" Depends)"
done
# The client library never brings Ceres or GeographicLib to a consumer: neither the
# development package's dependencies nor the shared library's NEEDED entries name them.
dev_deps=$(dpkg-deb -f "$build"/packages/libmagcal-client-dev_*.deb Depends)
if grep -qiE 'ceres|geographiclib' <<<"$dev_deps"; then
  fail "libmagcal-client-dev depends on Ceres or GeographicLib: $dev_deps"
fi
needed=$(readelf -d "$build"/clients/libmagcal-client.so | grep NEEDED | grep -Eo '\[.*\]' | tr -d '[]' | tr '\n' ' ')
echo "   libmagcal-client.so NEEDED: $needed"
if grep -qiE 'ceres|geographic|glog' <<<"$needed"; then fail "libmagcal-client.so links $needed"; fi
so=$(dpkg-deb -c "$build"/packages/magcal-client_*.deb | awk '{print $6}' | grep 'libmagcal-client\.so\.[0-9.]*$' | head -n 1)
[[ -n $so ]] || fail "magcal-client carries no libmagcal-client.so.N"

# ---- 2. a fresh root filesystem, the packages installed there with apt
# The root filesystem: debootstrap's minbase plus the consumer's build tools (cmake, g++,
# make, pkg-config), cached as a second tarball; nothing of magcal is in it.
tarball=$(magcal_bookworm_cxx_tarball "$cache") || fail "could not make the root filesystem with the build tools"
root=$(mktemp -d /var/tmp/magcal-package.XXXXXX)
chmod 0755 "$root"
log "unpacking $tarball into $root"
tar -C "$root" -xf "$tarball"
chmod 0755 "$root"   # the tarball's "./" came from a mktemp -d (0700): users other than root need /
cp /etc/resolv.conf "$root/etc/resolv.conf"
mount -t proc proc "$root/proc"
mount --rbind /dev "$root/dev"
mount --make-rslave "$root/dev"
# apt's downloads and lists persist between runs (the root filesystem itself is new).
mkdir -p "$cache/apt-archives/partial" "$cache/apt-lists/partial"
apt_uid=$(awk -F: '$1 == "_apt" { print $3 }' "$root/etc/passwd")
chown "${apt_uid:-0}:0" "$cache/apt-archives/partial" "$cache/apt-lists/partial"
chmod 0700 "$cache/apt-archives/partial" "$cache/apt-lists/partial"
mount --bind "$cache/apt-archives" "$root/var/cache/apt/archives"
mount --bind "$cache/apt-lists" "$root/var/lib/apt/lists"
mkdir -p "$root/root/debs" "$root/root/consumer"
cp "${debs[@]}" "$root/root/debs/"
cp tests/consumer/CMakeLists.txt tests/consumer/consumer.cc tests/consumer/build-with-pkg-config.sh \
  "$root/root/consumer/"

in_chroot() {
  chroot "$root" /usr/bin/env -i HOME=/root TERM=dumb LANG=C.UTF-8 \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$@"
}

port=""
for candidate in $(shuf -i 20000-29999 -n 20); do
  if [[ -z $(ss -Hltn "sport = :$candidate") ]]; then port=$candidate; break; fi
done
[[ -n $port ]] || fail "no free loopback port found"

cat >"$root/root/check.sh" <<'INNER'
#!/bin/bash
set -euo pipefail
port=$1
step() { echo "-- [${SECONDS}s] $*"; }
export DEBIAN_FRONTEND=noninteractive
step "apt-get install ./debs/*.deb"
cd /root
apt-get update -qq
apt-get install -y -qq --no-install-recommends ./debs/*.deb >/root/apt.log 2>&1 ||
  { tail -n 30 /root/apt.log; exit 1; }
dpkg-query -W -f='   ${Package} ${Version}\n' magcal-server magcal-client libmagcal-client-dev

step "what the package set up"
getent passwd magcal | grep -q ':/var/lib/magcal:/usr/sbin/nologin$' || { echo "no system user magcal"; exit 1; }
[ "$(stat -c %U:%a /var/lib/magcal)" = "magcal:750" ] || { echo "/var/lib/magcal: $(stat -c %U:%a /var/lib/magcal)"; exit 1; }
unit=/usr/lib/systemd/system/magcal-server.service
for line in User=magcal StateDirectory=magcal EnvironmentFile=-/etc/default/magcal NoNewPrivileges=yes ProtectSystem=strict; do
  grep -qx "$line" "$unit" || { echo "$unit lacks $line"; exit 1; }
done
grep -q '^MAGCAL_DB=/var/lib/magcal/magcal.db$' /etc/default/magcal
dpkg-query -W -f='${Conffiles}\n' magcal-server | grep -q /etc/default/magcal || { echo "/etc/default/magcal is no conffile"; exit 1; }
ls /usr/share/magcal/geomag/igrf14.wmm >/dev/null
magcal --version
magcal-server --version
magcal --version | grep -Eq '^magcal [0-9]+\.[0-9]+\.[0-9]+ \(revision [^ ]+\)$'
magcal-server --version | grep -Eq '^magcal-server [0-9]+\.[0-9]+\.[0-9]+ \(revision [^ ]+\)$'

step "the server, started with the unit's ExecStart as user magcal, on 127.0.0.1:$port"
# The operator's one edit: the address (the default 8080 may be taken on this machine).
sed -i "s/^MAGCAL_LISTEN=.*/MAGCAL_LISTEN=127.0.0.1:$port/" /etc/default/magcal
exec_start=$(sed -n 's/^ExecStart=//p' "$unit")
workdir=$(sed -n 's/^WorkingDirectory=//p' "$unit")
(
  set -a
  . /etc/default/magcal
  set +a
  cd "$workdir"
  # systemd splits $MAGCAL_FLAGS at spaces, as sh does here.
  exec setpriv --reuid=magcal --regid=magcal --init-groups sh -c "exec $exec_start"
) >/root/server.log 2>&1 &
server=$!
http() {  # METHOD PATH: prints the whole HTTP/1.0 answer
  exec 3<>/dev/tcp/127.0.0.1/$port || return 1
  printf '%s %s HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' "$1" "$2" >&3
  cat <&3
  exec 3<&-
}
ready=""
for _ in $(seq 1 100); do
  kill -0 "$server" 2>/dev/null || { echo "the server exited:"; cat /root/server.log; exit 1; }
  if http GET /readyz 2>/dev/null | head -n 1 | grep -q ' 200 '; then ready=1; break; fi
  sleep 0.2
done
[ -n "$ready" ] || { echo "/readyz did not answer 200"; cat /root/server.log; exit 1; }
echo "   GET /readyz: 200"
grep -q '"geomag_dir":"/usr/share/magcal/geomag"' /root/server.log ||
  { echo "the server did not use the installed models:"; cat /root/server.log; exit 1; }
livez=$(http GET /livez | tail -n 1)
echo "   GET /livez: $livez"
echo "$livez" | grep -q "\"version\":\"$(magcal-server --version | cut -d' ' -f2)\""
magcal-server healthcheck --listen "127.0.0.1:$port"

step "POST: magcal simulate | magcal submit (both installed)"
export MAGCAL_SERVER=http://127.0.0.1:$port MAGCAL_CACHE_DIR=/root/magcal-cache
# A small protocol (one turn of 36 samples per setting): enough for an accepted
# calibration, cheap to solve four more times for the consumers below.
magcal simulate --samples-per-turn 36 --turns 1 -o /root/run.json
magcal submit PKG-CHECK-1 /root/run.json >/root/submit.out
head -c 300 /root/submit.out; echo
magcal params PKG-CHECK-1 >/dev/null

step "tests/consumer against the installed libmagcal-client-dev"
cmake -S /root/consumer -B /root/consumer-build >/root/consumer-cmake.log 2>&1 ||
  { cat /root/consumer-cmake.log; exit 1; }
cmake --build /root/consumer-build -j 2 >>/root/consumer-cmake.log 2>&1 || { cat /root/consumer-cmake.log; exit 1; }
sh /root/consumer/build-with-pkg-config.sh /root/consumer-pc
for exe in /root/consumer-build/magcal-consumer /root/consumer-build/magcal-consumer-static \
           /root/consumer-pc/magcal-consumer-pc /root/consumer-pc/magcal-consumer-pc-static; do
  echo "   $(basename "$exe"): $(ldd "$exe" | grep -Eo 'lib(magcal-client|ceres|Geographic)[^ ]*' | sort -u | tr '\n' ' ')"
  # (grep >/dev/null, not grep -q: under pipefail an early exit of grep fails ldd)
  if ldd "$exe" | grep -E 'libceres|libGeographic' >/dev/null; then echo "$exe links Ceres or GeographicLib"; exit 1; fi
  "$exe" "$MAGCAL_SERVER" "PKG-CONSUMER-$(basename "$exe")" /root/run.json | sed 's/^/     /'
done
ldd /root/consumer-build/magcal-consumer | grep libmagcal-client.so >/dev/null || { echo "not linked to the shared library"; exit 1; }
if ldd /root/consumer-build/magcal-consumer-static | grep libmagcal-client >/dev/null; then echo "static consumer links the .so"; exit 1; fi

step "SIGTERM, then apt-get purge: /var/lib/magcal stays"
kill -TERM "$server"
rc=0
wait "$server" || rc=$?
[ "$rc" -eq 0 ] || { echo "server exit status $rc after SIGTERM"; cat /root/server.log; exit 1; }
db_size=$(stat -c %s /var/lib/magcal/magcal.db)
apt-get purge -y -qq magcal-server magcal-client libmagcal-client-dev >/root/purge.log 2>&1 || { cat /root/purge.log; exit 1; }
if dpkg-query -W -f='${Status}\n' magcal-server 2>/dev/null | grep -q installed; then echo "still installed"; exit 1; fi
[ ! -e /usr/bin/magcal-server ] && [ ! -e /usr/share/magcal/geomag/igrf14.wmm ] || { echo "files remain"; exit 1; }
[ -s /var/lib/magcal/magcal.db ] || { echo "/var/lib/magcal/magcal.db is gone"; exit 1; }
echo "   [${SECONDS}s] /var/lib/magcal/magcal.db kept ($db_size bytes before, $(stat -c %s /var/lib/magcal/magcal.db) after)"
INNER
chmod +x "$root/root/check.sh"
log "installing and checking inside the chroot"
if ! in_chroot /root/check.sh "$port" >"$build/package-check.log" 2>&1; then
  cat "$build/package-check.log" >&2
  fail "the installed packages failed the check (log above; $build/package-check.log)"
fi
sed 's/^/   /' "$build/package-check.log"
log "passed in $((SECONDS - t0))s"
