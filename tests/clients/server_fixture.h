#pragma once
// The fixture of the end-to-end client tests: the real magcal-server on a free loopback port
// with its database in the test's scratch directory, and the environment that points the
// `magcal` tool at it with a cache of its own.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "magcal/testing/server_process.h"
#include "magcal/testing/temp_dir.h"

namespace magcal::testing {

class WithServer : public ::testing::Test {
 protected:
  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  void SetUp() override {
    std::filesystem::create_directories(dir_.path() / "server");
    ServerProcess::Options options;
    options.directory = dir_.path() / "server";
    server_ = std::make_unique<ServerProcess>(options);
  }
  [[nodiscard]] std::map<std::string, std::string> Env() const {
    return {{"MAGCAL_SERVER", server_->url()}, {"MAGCAL_CACHE_DIR", dir_ / "cache"}};
  }
};

}  // namespace magcal::testing
