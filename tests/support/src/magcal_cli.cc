#include "magcal/testing/magcal_cli.h"

#include <gtest/gtest.h>

#include "magcal/testing/build_paths.h"

namespace magcal::testing {

RunResult Magcal(const std::vector<std::string>& args, std::map<std::string, std::string> env,
                 const std::string& stdin_path) {
  std::vector<std::string> argv = {build_paths::kCliBinary};
  argv.insert(argv.end(), args.begin(), args.end());
  for (const char* name : {"MAGCAL_SERVER", "MAGCAL_KEY", "MAGCAL_CACHE_DIR"}) {
    env.emplace(name, "");
  }
  return RunProcess(argv, env, stdin_path);
}

void ExpectOneErrorLine(const RunResult& r, const std::string& needle) {
  const auto lines = r.ErrLines();
  ASSERT_EQ(lines.size(), 1U) << r.err;
  EXPECT_TRUE(lines[0].starts_with("magcal: error: ")) << lines[0];
  EXPECT_NE(lines[0].find(needle), std::string::npos) << lines[0];
}

}  // namespace magcal::testing
