# Sourced by the scripts that build (deploy/test.sh, deploy/start.sh, deploy/container-smoke.sh,
# .ci/run and tests/benchmarks/dev_loop.sh).
# magcal_ccache_env: the compiler cache shared by every build on this machine, the image build
# of deploy/container-smoke.sh included (mounted into the build stage). It lives outside the
# work tree, so that a fresh clone (every CI run) finds the objects of the previous run;
# CCACHE_BASEDIR makes the paths relative so that two clones in different folders share it.
# ccache hashes the locale variables: they are fixed to the image's (deploy/Dockerfile).
magcal_ccache_env() {
  export CCACHE_DIR=${MAGCAL_CCACHE_DIR:-${CCACHE_DIR:-/var/cache/magcal/ccache}}
  export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=1 CCACHE_COMPILERCHECK=content LANG=C.UTF-8
  unset LC_ALL LC_CTYPE LC_MESSAGES
  mkdir -p "$CCACHE_DIR"
  # The size limit goes into the cache's own ccache.conf, so that the image build's ccache
  # (which sees only the mounted folder) keeps to it too. A plain and a sanitized tree and
  # the image's objects take about 3 GB.
  ccache --max-size "${MAGCAL_CCACHE_SIZE:-12G}" >/dev/null
}
