#!/bin/sh
# Builds tests/consumer/consumer.cc against the installed client library with
# pkg-config and the compiler only (no CMake): magcal-consumer-pc links the shared
# library, magcal-consumer-pc-static the static one (pkg-config --static).
#   tests/consumer/build-with-pkg-config.sh OUTPUT_DIR
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:?usage: build-with-pkg-config.sh OUTPUT_DIR}
mkdir -p "$out"
CXX=${CXX:-c++}
# One compilation, two links.
# shellcheck disable=SC2046 # pkg-config's flags are meant to be split into words
$CXX -std=c++20 -c -o "$out/consumer.o" "$here/consumer.cc" $(pkg-config --cflags magcal-client)
# shellcheck disable=SC2046
$CXX -o "$out/magcal-consumer-pc" "$out/consumer.o" $(pkg-config --libs magcal-client)
libdir=$(pkg-config --variable=libdir magcal-client)
# shellcheck disable=SC2046
$CXX -o "$out/magcal-consumer-pc-static" "$out/consumer.o" "$libdir/libmagcal-client.a" \
  $(pkg-config --static --libs magcal-client | sed 's/-lmagcal-client//')
