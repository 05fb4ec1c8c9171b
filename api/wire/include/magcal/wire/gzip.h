#pragma once
// gzip (RFC 1952) helpers shared by the server and the clients, on zlib.

#include <cstddef>
#include <string>
#include <string_view>

#include "magcal/common/error.h"

namespace magcal::wire {

/// A gzip body that is refused. kind() is ErrorKind::kInvalidArgument; the
/// HTTP layer answers 413 when too_large() (the gzip-bomb guard), else 400.
class GzipError : public magcal::Error {
 public:
  GzipError(const std::string& message, bool too_large)
      : magcal::Error(ErrorKind::kInvalidArgument, message), too_large_(too_large) {}
  [[nodiscard]] bool too_large() const noexcept { return too_large_; }

 private:
  bool too_large_;
};

/// gzip-compresses `data` (zlib level 1..9, default 6).
std::string GzipCompress(std::string_view data, int level = 6);

/// Decompresses a gzip stream (one or more concatenated members). Throws
/// GzipError with too_large() == true as soon as the output would exceed
/// `max_output_bytes` (never allocating beyond it), and GzipError with a
/// sentence for corrupt, truncated or trailing-garbage input.
std::string GzipDecompress(std::string_view data, std::size_t max_output_bytes);

/// True when `data` starts with the gzip magic bytes 1f 8b.
bool LooksLikeGzip(std::string_view data);

}  // namespace magcal::wire
