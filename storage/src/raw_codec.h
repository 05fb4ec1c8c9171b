#pragma once
// How raw sample bodies are kept: deflated with zlib when that helps (CSV and JSON
// sample tables shrink to about a third), stored as is when the client already sent
// them compressed. A SHA-256 of the received bytes is kept and checked on every read,
// so a damaged blob is reported instead of served.

#include <cstddef>
#include <string>
#include <string_view>

#include "magcal/store/records.h"

namespace magcal::storage {

using EncodedRaw = store::EncodedSamples;

/// Prepares `bytes` for storage. `content_encoding` is the HTTP Content-Encoding the bytes
/// arrived with ("" or "identity" = uncompressed).
EncodedRaw EncodeRaw(std::string_view bytes, std::string_view content_encoding);

/// The calibration's raw samples as prepared ahead by the caller (Store::EncodeSamples), or
/// EncodeRaw of them now, into `scratch`.
const EncodedRaw& EncodedOrNow(const store::NewCalibration& calibration, EncodedRaw& scratch);

/// Restores the received bytes; throws store::StorageError (kInternal) if the stored data
/// does not inflate to `size` bytes with digest `sha256_hex`.
std::string DecodeRaw(bool deflated, std::string_view stored, std::size_t size,
                      std::string_view sha256_hex, std::string_view calibration_id);

}  // namespace magcal::storage
