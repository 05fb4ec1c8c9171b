#pragma once
// How raw sample bodies are kept: deflated with zlib when that helps (CSV and JSON
// sample tables shrink to about a third), stored as is when the client already sent
// them compressed. A SHA-256 of the received bytes is kept and checked on every read,
// so a damaged blob is reported instead of served.

#include <cstddef>
#include <string>
#include <string_view>

namespace magcal::storage {

struct EncodedRaw {
  bool deflated = false;  ///< true: `deflated_bytes` holds the zlib stream; false: store as is
  std::string deflated_bytes;
  std::string sha256_hex;  ///< of the bytes as received
};

/// Prepares `bytes` for storage. `content_encoding` is the HTTP Content-Encoding the bytes
/// arrived with ("" or "identity" = uncompressed).
EncodedRaw EncodeRaw(std::string_view bytes, std::string_view content_encoding);

/// Restores the received bytes; throws store::StorageError (kInternal) if the stored data
/// does not inflate to `size` bytes with digest `sha256_hex`.
std::string DecodeRaw(bool deflated, std::string_view stored, std::size_t size,
                      std::string_view sha256_hex, std::string_view calibration_id);

}  // namespace magcal::storage
