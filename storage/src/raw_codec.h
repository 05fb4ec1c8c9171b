#pragma once
// How raw sample bodies are kept: compressed with zstd when that helps (JSON sample tables
// shrink to about a fourth, CSV to a fifth), stored as is when the client already sent them
// compressed. Rows written before schema version 3 (PostgreSQL 2) were deflated with zlib
// and stay so; they are read back forever. A SHA-256 of the received bytes is kept and
// checked on every read, so a damaged blob is reported instead of served.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "magcal/store/records.h"

namespace magcal::storage {

/// The values of raw_samples.codec.
inline constexpr std::string_view kCodecIdentity = "identity";  ///< stored as received
inline constexpr std::string_view kCodecZlib = "zlib";  ///< zlib format (RFC 1950); read only
inline constexpr std::string_view kCodecZstd = "zstd";  ///< one zstd frame (RFC 8878)

using EncodedRaw = store::EncodedSamples;

/// The raw_samples.codec of `raw`.
inline std::string_view CodecOf(const EncodedRaw& raw) {
  return raw.deflated ? kCodecZstd : kCodecIdentity;
}

/// Prepares `bytes` for storage. `content_encoding` is the HTTP Content-Encoding the bytes
/// arrived with ("" or "identity" = uncompressed); `sha256_hex` their digest if the caller
/// computed it already (else it is computed here).
EncodedRaw EncodeRaw(std::string_view bytes, std::string_view content_encoding,
                     const std::optional<std::string>& sha256_hex = std::nullopt);

/// The calibration's raw samples as prepared ahead by the caller (Store::EncodeSamples), or
/// EncodeRaw of them now, into `scratch`.
const EncodedRaw& EncodedOrNow(const store::NewCalibration& calibration, EncodedRaw& scratch);

/// Restores the received bytes from a row of codec `codec` (kCodecIdentity, kCodecZlib or
/// kCodecZstd); throws store::StorageError (kInternal) if the stored data does not decode to
/// `size` bytes with digest `sha256_hex`, or the codec is none of those.
std::string DecodeRaw(std::string_view codec, std::string_view stored, std::size_t size,
                      std::string_view sha256_hex, std::string_view calibration_id);

}  // namespace magcal::storage
