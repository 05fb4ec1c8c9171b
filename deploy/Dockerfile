# syntax=docker/dockerfile:1
# magcal-server container image: a build stage with the same install script the
# README uses, and a runtime stage with only the shared libraries the server needs.
#
#   podman build --isolation=chroot --network=host --pull=never --format docker \
#     -f deploy/Dockerfile -t magcal:latest .     (--format docker keeps the HEALTHCHECK)
#   docker build -f deploy/Dockerfile -t magcal:latest .   (BuildKit reads Dockerfile.dockerignore)
#
# The runtime stage runs as uid 10001, writes only to /var/lib/magcal (a volume:
# SQLite keeps -wal and -shm files beside the database, so mount a directory, never
# a single file) and /tmp (mount a tmpfs there with a read-only root filesystem).
# See docs/operations.md for start, keys, backup and upgrade.

ARG DEBIAN_IMAGE=docker.io/library/debian:bookworm-slim
# Two final stages, the same but for where the server comes from:
#   runtime (the default, the last stage) compiles it in the build stage below, from this
#     repository alone;
#   runtime-prebuilt (--target runtime-prebuilt) takes a server compiled before on a Debian 12
#     machine from prebuilt/ in the build context, laid out as the build stage's /out
#     (deploy/lib/image-input.sh stages it): CI puts there the very binary its plain suite has
#     just tested, and the build stage with its compiler toolchain is then never built
#     (docs/operations.md §10).
# Not one stage chosen by an ARG (FROM ${ARG}): buildah 1.28 (Debian 12's podman 4.3) skips the
# stages it thinks unused without expanding an ARG's default, and then finds no "build" stage.

# ---- build -------------------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS build
# The install script alone first, so the dependency layer is cached across source edits.
COPY deploy/install-deps.sh /src/deploy/install-deps.sh
RUN /src/deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
# Only what the server build reads: no build trees, tests or docs from the context.
COPY CMakeLists.txt /src/
COPY cmake /src/cmake
COPY core /src/core
COPY storage /src/storage
COPY api /src/api
COPY server /src/server
COPY clients /src/clients
COPY data /src/data
# The server target only (no tests, no benchmarks), with the flags of deploy/test.sh's
# plain suite (-O2, warnings as errors), in the same relative place (build/plain), through
# a compiler cache that can be mounted from the machine, so that a second image build
# compiles only what changed:
#   podman build -v /var/cache/magcal/ccache:/ccache --build-arg MAGCAL_CCACHE_DIR=/ccache ...
# (deploy/container-smoke.sh does). Without it ccache still runs, with an empty cache.
ARG MAGCAL_CCACHE_DIR=/tmp/ccache
# ccache hashes the locale: the same as deploy/test.sh sets.
ENV LANG=C.UTF-8
RUN CCACHE_DIR="$MAGCAL_CCACHE_DIR" CCACHE_BASEDIR=/src CCACHE_NOHASHDIR=1 \
      CCACHE_COMPILERCHECK=content \
    cmake -S /src -B /src/build/plain -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGCAL_WERROR=ON \
      -DMAGCAL_BUILD_TESTS=OFF -DMAGCAL_BUILD_BENCHMARKS=OFF >/dev/null \
 && CCACHE_DIR="$MAGCAL_CCACHE_DIR" CCACHE_BASEDIR=/src CCACHE_NOHASHDIR=1 \
      CCACHE_COMPILERCHECK=content \
    cmake --build /src/build/plain -j"$(nproc)" --target magcal-server \
 && (CCACHE_DIR="$MAGCAL_CCACHE_DIR" ccache --show-stats || true) \
 && install -D -m 0755 -s /src/build/plain/server/magcal-server /out/usr/local/bin/magcal-server \
 && install -d /out/usr/local/share/magcal/geomag \
 && install -m 0644 /src/build/plain/geomag/*.wmm /src/build/plain/geomag/*.wmm.cof \
      /out/usr/local/share/magcal/geomag/
COPY deploy/container/magcal-entrypoint /out/usr/local/bin/magcal-entrypoint
RUN chmod 0755 /out/usr/local/bin/magcal-entrypoint

# ---- prebuilt: the same /out, compiled elsewhere -------------------------------------------
FROM scratch AS prebuilt
COPY prebuilt/ /out/

# ---- runtime -----------------------------------------------------------------------------
# runtime-base holds everything but magcal itself (the image's settings included), so that it
# can be built (and cached) before the server exists: deploy/ci-prepare.sh does, while CI
# compiles.
FROM ${DEBIAN_IMAGE} AS runtime-base
COPY deploy/install-deps.sh /tmp/install-deps.sh
# tini is PID 1: it forwards SIGTERM to the server (which then drains and stops)
# and reaps any zombie, so the server never has to be an init process.
RUN /tmp/install-deps.sh --runtime \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends tini \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /tmp/install-deps.sh \
 && groupadd --system --gid 10001 magcal \
 && useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/magcal --no-create-home \
      --shell /usr/sbin/nologin magcal \
 && install -d -o 10001 -g 10001 -m 0750 /var/lib/magcal

ENV MAGCAL_LISTEN=0.0.0.0:8080 \
    MAGCAL_DB=/var/lib/magcal/magcal.db \
    MAGCAL_GEOMAG_DIR=/usr/local/share/magcal/geomag \
    MAGCAL_BOOTSTRAP_KEY_FILE=/var/lib/magcal/bootstrap-admin.key \
    TMPDIR=/tmp

VOLUME ["/var/lib/magcal"]
EXPOSE 8080
# Numeric, so that Kubernetes' runAsNonRoot can verify it without reading /etc/passwd.
USER 10001:10001
WORKDIR /var/lib/magcal
HEALTHCHECK --interval=15s --timeout=5s --start-period=20s --retries=3 \
  CMD ["/usr/local/bin/magcal-server", "healthcheck"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/bin/tini", "--", "/usr/local/bin/magcal-entrypoint"]
CMD []

FROM runtime-base AS runtime-prebuilt
COPY --from=prebuilt /out/ /

FROM runtime-base AS runtime
COPY --from=build /out/ /
