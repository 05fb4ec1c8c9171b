#pragma once
// The `magcal` command-line tool in a test. Its path is compiled into this library
// (build_paths.h).

#include <map>
#include <string>
#include <vector>

#include "magcal/testing/process.h"

namespace magcal::testing {

/// Runs the `magcal` tool built with these tests with `args`; the caller's
/// MAGCAL_SERVER, MAGCAL_KEY and MAGCAL_CACHE_DIR never leak in (`env` may set them).
RunResult Magcal(const std::vector<std::string>& args, std::map<std::string, std::string> env = {},
                 const std::string& stdin_path = {});

/// GoogleTest expectations: exactly one line on stderr, "magcal: error: ..."
/// containing `needle`.
void ExpectOneErrorLine(const RunResult& r, const std::string& needle);

}  // namespace magcal::testing
