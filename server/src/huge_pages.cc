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

/// What the re-exec adds to GLIBC_TUNABLES, each unless the operator's value names it.
/// glibc backs only the main arena (and blocks of their own mapping) with huge pages:
/// the other arenas, one per busy thread, grow in 4 KiB pages, which cost a fault each
/// (~2 ms per MB on a VM) and were most of a solve's small arrays. One arena puts every
/// thread's blocks on huge pages; a larger per-thread cache of small blocks keeps the
/// GETs' many small allocations off that arena's lock (docs/benchmarks.md,
/// "First touches on this VM").
struct Setting {
  const char* name;
  const char* value;
};
constexpr std::array<Setting, 3> kSettings{
    {{kTunable, "1"}, {"glibc.malloc.arena_max", "1"}, {"glibc.malloc.tcache_count", "64"}}};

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

bool Mentions(const char* tunables, const char* name = kTunable) {
  return tunables != nullptr && std::strstr(tunables, name) != nullptr;
}

bool TurnedOff(const char* choice) { return choice != nullptr && std::strcmp(choice, "off") == 0; }

}  // namespace

bool ShouldReexecForHugePages(const std::string& thp_enabled, const char* tunables,
                              const char* choice) {
  return Selected(thp_enabled, "madvise") && !Mentions(tunables) && !TurnedOff(choice);
}

std::string TunablesForReexec(const char* tunables) {
  std::string value = tunables != nullptr ? tunables : "";
  for (const Setting& setting : kSettings) {
    if (Mentions(tunables, setting.name)) continue;
    if (!value.empty()) value += ':';
    value = value + setting.name + "=" + setting.value;
  }
  return value;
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
  const std::string value = TunablesForReexec(tunables);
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
