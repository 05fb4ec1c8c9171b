#pragma once
// Reading a request body under the caps of ServerOptions.

#include <string>
#include <string_view>

#include "call.h"

namespace magcal::api::detail {

/// The media type of Content-Type, lower case, without parameters ("text/csv").
std::string MediaType(const httplib::Request& req);

/// Reads the whole body (inflated when Content-Encoding is gzip), never holding more than
/// options.max_decompressed_bytes. Throws HttpError(kPayloadTooLarge) over the cap and
/// Error(kInvalidArgument) for a truncated body or a corrupt gzip stream.
std::string ReadBody(Call& call);

}  // namespace magcal::api::detail
