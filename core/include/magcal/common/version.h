#pragma once
// The release version and source revision this build was made from
// (cmake/MagcalVersion.cmake; the scheme is in CHANGELOG.md).

#include <string>
#include <string_view>

namespace magcal {

/// The release version, MAJOR.MINOR.PATCH (project(VERSION) in CMakeLists.txt).
[[nodiscard]] std::string_view Version();

/// The source revision: `git describe --always --dirty` at configure time, or
/// MAGCAL_SOURCE_REVISION for builds from a tarball; "unknown" if neither said.
[[nodiscard]] std::string_view SourceRevision();

/// "PROGRAM VERSION (revision REVISION)", the line `--version` prints.
[[nodiscard]] std::string VersionLine(std::string_view program);

}  // namespace magcal
