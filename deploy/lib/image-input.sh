# Sourced by deploy/container-smoke.sh.
# magcal_image_input BUILD_DIR CONTEXT: makes CONTEXT a build context for deploy/Dockerfile's
# "prebuilt" flavour (--target runtime-prebuilt): the server of the build tree
# BUILD_DIR (brought up to date first, a no-op after deploy/test.sh), stripped, with its
# geomagnetic models and the entrypoint, in CONTEXT/prebuilt/ laid out as the Dockerfile's
# build stage lays out /out; and CONTEXT/deploy/install-deps.sh, which the runtime stage runs.
# BUILD_DIR must be a build of this Debian release (the image's libraries are resolved by ldd
# in the smoke, so a mismatch fails there) with the build stage's flags: deploy/test.sh's
# build/plain is (RelWithDebInfo, -Werror, the machine's g++).
magcal_image_input() {
  local build=$1 ctx=$2
  [[ -f $build/CMakeCache.txt ]] || { echo "image-input: $build is not a build tree" >&2; return 1; }
  grep -qx 'CMAKE_BUILD_TYPE:STRING=RelWithDebInfo' "$build/CMakeCache.txt" ||
    { echo "image-input: $build is not a RelWithDebInfo build (the image's flags)" >&2; return 1; }
  if grep -qx 'MAGCAL_SANITIZE:BOOL=ON' "$build/CMakeCache.txt"; then
    echo "image-input: $build is a sanitized build" >&2
    return 1
  fi
  cmake --build "$build" --target magcal-server >/dev/null
  local out=$ctx/prebuilt
  rm -rf "$out"
  install -D -m 0755 -s "$build/server/magcal-server" "$out/usr/local/bin/magcal-server"
  install -d "$out/usr/local/share/magcal/geomag"
  install -m 0644 "$build"/geomag/*.wmm "$build"/geomag/*.wmm.cof "$out/usr/local/share/magcal/geomag/"
  install -m 0755 deploy/container/magcal-entrypoint "$out/usr/local/bin/magcal-entrypoint"
  install -D -m 0755 deploy/install-deps.sh "$ctx/deploy/install-deps.sh"
}
