#!/usr/bin/env bash
# Installs what is missing, builds magcal (Release) and starts the service on
# its embedded default: SQLite file var/magcal.db, listening on 127.0.0.1:8080.
# Extra arguments are passed to magcal-server (see magcal-server --help).
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
source deploy/lib/ccache.sh
magcal_ccache_env
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release -DMAGCAL_BUILD_TESTS=OFF \
  -DMAGCAL_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/release -j"$(nproc)" --target magcal-server
mkdir -p var
exec build/release/server/magcal-server --listen 127.0.0.1:8080 --db var/magcal.db "$@"
