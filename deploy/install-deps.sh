#!/usr/bin/env bash
# Installs the Debian 12 packages magcal needs to build and test, and only
# those that are missing; safe to re-run. Run as root.
#   deploy/install-deps.sh            build + test dependencies
#   deploy/install-deps.sh --runtime  only the shared libraries the server needs
set -euo pipefail

build_pkgs=(
  build-essential cmake pkg-config git ca-certificates ccache
  libeigen3-dev libceres-dev libgeographiclib-dev libcpp-httplib-dev
  nlohmann-json3-dev libcli11-dev libsqlite3-dev zlib1g-dev libssl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nginx-light clang-14 libclang-rt-14-dev
)
# nginx-light: tests/server/hostile_input_test.cc runs the hostile-input suite through
# deploy/nginx's config as well; clang-14 + libclang-rt-14-dev (libFuzzer): deploy/fuzz.sh.
# The shared libraries magcal-server links (checked with ldd in the container image by
# deploy/container-smoke.sh); their own dependencies (glog, BLAS, SuiteSparse, brotli,
# libstdc++) come with them. No ca-certificates: the server makes no outgoing TLS calls.
runtime_pkgs=(
  libceres3 libgeographiclib23 libcpp-httplib0.11 libsqlite3-0 zlib1g libssl3
)

pkgs=("${build_pkgs[@]}")
if [[ "${1:-}" == "--runtime" ]]; then pkgs=("${runtime_pkgs[@]}"); fi

missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#pkgs[@]} packages already installed"
  exit 0
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "install-deps: missing packages (${missing[*]}); run this script as root" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
