#pragma once
// Where this build's tests find what they need: the source tree, the binaries under test and
// Debian's python3. The values are compiled into one generated file of their own
// (tests/support/CMakeLists.txt), not into -D flags of every test file: an absolute path in a
// file's compile command makes it a compiler-cache miss in every new clone (docs/operations.md
// §10), and this way only that one small file is.

namespace magcal::testing::build_paths {

extern const char kSourceDir[];     ///< the source tree (the clone), no trailing slash
extern const char kServerBinary[];  ///< this build's magcal-server
extern const char kCliBinary[];     ///< this build's magcal
extern const char kPython3[];       ///< Debian's /usr/bin/python3 (tests/server/parse_metrics.py)

}  // namespace magcal::testing::build_paths
