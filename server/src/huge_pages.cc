#include "huge_pages.h"

#include <unistd.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

namespace magcal::server {
namespace {

constexpr const char* kThpSetting = "/sys/kernel/mm/transparent_hugepage/enabled";
constexpr const char* kTunable = "glibc.malloc.hugetlb";

std::string ReadThpSetting() {
  std::ifstream in(kThpSetting);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The kernel's choice is the bracketed word: "always [madvise] never".
bool Selected(const std::string& thp_enabled, const char* word) {
  return thp_enabled.find(std::string("[") + word + "]") != std::string::npos;
}

bool Mentions(const char* tunables) {
  return tunables != nullptr && std::strstr(tunables, kTunable) != nullptr;
}

bool TurnedOff(const char* choice) { return choice != nullptr && std::strcmp(choice, "off") == 0; }

}  // namespace

bool ShouldReexecForHugePages(const std::string& thp_enabled, const char* tunables,
                              const char* choice) {
  return Selected(thp_enabled, "madvise") && !Mentions(tunables) && !TurnedOff(choice);
}

void ReexecForHugePages(char** argv) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (!ShouldReexecForHugePages(ReadThpSetting(), tunables, std::getenv("MAGCAL_HUGE_PAGES"))) {
    return;
  }
  // The binary's own path, not /proc/self/exe: the kernel names a process after the file
  // it executes, and ps, pgrep and the container's checks should keep seeing magcal-server.
  std::array<char, 4096> self{};
  const ssize_t n = ::readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (n <= 0 || static_cast<std::size_t>(n) >= self.size() - 1) return;
  // A copy: setenv replaces the string `tunables` points into.
  const std::optional<std::string> before =
      tunables != nullptr ? std::optional<std::string>(tunables) : std::nullopt;
  std::string value = std::string(kTunable) + "=1";
  if (before && !before->empty()) value = *before + ":" + value;
  if (::setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  ::execv(self.data(), argv);
  // Only reached if the exec failed (no /proc, say): carry on with 4 KiB pages, and say so.
  if (before) {
    ::setenv("GLIBC_TUNABLES", before->c_str(), 1);
  } else {
    ::unsetenv("GLIBC_TUNABLES");
  }
}

HugePagesState CurrentHugePages() {
  const std::string thp = ReadThpSetting();
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (Selected(thp, "always")) return {true, "the kernel backs every large block (THP always)"};
  if (thp.empty()) return {false, "the kernel offers no transparent huge pages"};
  if (Selected(thp, "never")) return {false, "the kernel's transparent huge pages are off"};
  if (TurnedOff(std::getenv("MAGCAL_HUGE_PAGES")) && !Mentions(tunables)) {
    return {false, "MAGCAL_HUGE_PAGES=off"};
  }
  if (Mentions(tunables)) {
    const bool on = std::strstr(tunables, "glibc.malloc.hugetlb=1") != nullptr;
    return {on, std::string("GLIBC_TUNABLES=") + tunables};
  }
  return {false, "the re-exec with glibc.malloc.hugetlb=1 failed"};
}

}  // namespace magcal::server
