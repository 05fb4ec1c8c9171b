#pragma once
// Scratch space of the tests: a fresh directory that goes away with everything in it, and
// whole-file reads and writes.

#include <filesystem>
#include <string>

namespace magcal::testing {

/// A fresh directory under the system temp dir (named after `prefix`, the process and a random
/// number), removed with everything in it on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "magcal-test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// The path of `name` inside the directory, as a string (for command lines).
  [[nodiscard]] std::string operator/(const std::string& name) const {
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

/// Whole file contents ("" if it cannot be read).
std::string ReadFile(const std::filesystem::path& path);
/// Replaces the file's contents with `text`.
void WriteFile(const std::filesystem::path& path, const std::string& text);

}  // namespace magcal::testing
