#pragma once
// Reading a request body under the caps of ServerOptions.

#include <cstddef>
#include <string>
#include <string_view>

#include "call.h"

namespace magcal::api::detail {

/// The media type of Content-Type, lower case, without parameters ("text/csv").
std::string MediaType(const httplib::Request& req);

/// From this size on, an uncompressed body is hashed (SHA-256) while it is received
/// (ConnStream::PrefetchBody), and a calibration's raw samples are encoded for the store
/// on a thread of their own while they are parsed and solved (calibration handlers).
inline constexpr std::size_t kLargeBodyBytes = std::size_t{8} << 20;

/// Reads the whole body (inflated when Content-Encoding is gzip), never holding more than
/// options.max_decompressed_bytes. Throws HttpError(kPayloadTooLarge) over the cap and
/// Error(kInvalidArgument) for a truncated body or a corrupt gzip stream. Sets
/// call.body_sha256 when the body returned is the one hashed as it arrived.
std::string ReadBody(Call& call);

}  // namespace magcal::api::detail
