#include "body.h"

#include <libdeflate.h>

#include <algorithm>
#include <memory>
#include <optional>

#include "connection.h"
#include "magcal/api/problem.h"
#include "magcal/common/error.h"
#include "magcal/wire/gzip.h"

namespace magcal::api::detail {
namespace {

/// Inflates a whole gzip body (one or more members, then at most zero padding) into at most
/// `cap` bytes, with libdeflate: its whole-buffer inflate is 2–3× zlib's streaming one
/// (docs/benchmarks.md, issue 16). Throws HttpError 413 as soon as the output would pass
/// `cap` (the size the trailer declares), and Error (400) for a body that is not a well-formed gzip
/// stream.
std::string InflateWhole(std::string_view gz, std::size_t cap) {
  // DEFLATE emits at most 258 bytes per 2 bits of stream (a length and a distance code of one
  // bit each): no gzip stream inflates past 1032x its size. The output buffer below is
  // written in full before inflating, so a trailer declaring more is refused here, before
  // a small body can make the server touch the memory it declares.
  constexpr std::size_t kMaxRatio = 1032;
  if (cap / kMaxRatio > gz.size()) {
    throw Error(ErrorKind::kInvalidArgument,
                "The gzip request body is corrupt: its trailer declares " + std::to_string(cap) +
                    " bytes inflated, more than its " + std::to_string(gz.size()) +
                    " bytes can hold (DEFLATE expands at most 1032:1).");
  }
  std::unique_ptr<libdeflate_decompressor, decltype(&libdeflate_free_decompressor)> d(
      libdeflate_alloc_decompressor(), &libdeflate_free_decompressor);
  if (!d) throw Error(ErrorKind::kUnavailable, "No memory to inflate the gzip request body.");
  std::string out(cap, '\0');
  std::size_t in = 0;
  std::size_t produced = 0;
  auto corrupt = [](const std::string& why) {
    return Error(ErrorKind::kInvalidArgument, "The gzip request body is corrupt: " + why + ".");
  };
  do {
    std::size_t used_in = 0;
    std::size_t used_out = 0;
    const libdeflate_result r =
        libdeflate_gzip_decompress_ex(d.get(), gz.data() + in, gz.size() - in,
                                      out.data() + produced, cap - produced, &used_in, &used_out);
    if (r == LIBDEFLATE_INSUFFICIENT_SPACE) {
      throw HttpError(HttpFailure::kPayloadTooLarge,
                      "The request body inflates to more than " + std::to_string(cap) +
                          " bytes, the size its gzip trailer declares.");
    }
    if (r != LIBDEFLATE_SUCCESS) {
      throw corrupt(in == 0 ? "it is not a gzip stream, or its data, checksum or size is wrong"
                            : "the data after its first member is not a gzip member");
    }
    in += used_in;
    produced += used_out;
  } while (in < gz.size() && gz.substr(in).find_first_not_of('\0') != std::string_view::npos);
  out.resize(produced);
  return out;
}

}  // namespace

std::string MediaType(const httplib::Request& req) {
  std::string type = req.get_header_value("Content-Type");
  type = type.substr(0, type.find(';'));
  while (!type.empty() && (type.back() == ' ' || type.back() == '\t')) type.pop_back();
  std::size_t start = 0;
  while (start < type.size() && (type[start] == ' ' || type[start] == '\t')) ++start;
  type = type.substr(start);
  for (char& c : type) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return type;
}

std::string ReadBody(Call& call) {
  std::size_t cap = call.services.options->max_decompressed_bytes;
  // A gzip body is held to the inflated size its trailer declares, 0 included: that is what
  // the server-wide body budget reserved for it (http_server.cc, Admit, which declares a
  // size for gzip bodies only).
  ConnStream* conn = CurrentConnection();
  const std::optional<std::size_t> declared =
      conn != nullptr ? conn->inflate_cap : std::optional<std::size_t>();
  if (declared) cap = std::min(cap, *declared);
  const std::string encoding = call.req.get_header_value("Content-Encoding");
  // The whole body is in the connection's buffer (prefetched before routing, checked against
  // Content-Length): taken over instead of copied through cpp-httplib, and a gzip body
  // inflated in one call instead of 16 KiB at a time through its zlib decompressor.
  const bool buffered = conn != nullptr && conn->declared_body > 0 && conn->BodyBytesRead() == 0 &&
                        conn->Buffered(conn->declared_body).size() == conn->declared_body;
  if (buffered && declared) {
    const std::string gz = conn->TakeBody(conn->declared_body);
    call.body_consumed = true;
    std::string body = InflateWhole(gz, cap);
    call.state.body_bytes = body.size();
    return body;
  }
  if (buffered && (encoding.empty() || encoding == "identity") && conn->declared_body <= cap) {
    call.body_sha256 = std::move(conn->body_sha256);  // of exactly these bytes, if set
    std::string body = conn->TakeBody(conn->declared_body);
    call.body_consumed = true;
    call.state.body_bytes = body.size();
    return body;
  }
  std::string body;
  const std::string& length = call.req.get_header_value("Content-Length");
  // The pre-routing guard has checked Content-Length against max_body_bytes. (A declared gzip
  // body is always whole in the buffer by now: Admit answers 408 otherwise.)
  if (!length.empty()) body.reserve(std::min<std::size_t>(std::stoull(length), cap));
  bool too_large = false;
  // cpp-httplib 0.11.4 built with CPPHTTPLIB_ZLIB_SUPPORT (Debian) inflates a
  // "Content-Encoding: gzip" body before it reaches this receiver and has no limit of its
  // own on the inflated size; counting here is what stops a gzip bomb, chunk by chunk,
  // before it is held in memory (tests/server/server_hardening_test.cc checks both).
  const bool ok = (*call.content)([&](const char* data, std::size_t n) {
    if (body.size() + n > cap) {
      too_large = true;
      return false;
    }
    body.append(data, n);
    return true;
  });
  call.body_consumed = ok;
  if (too_large) {
    throw HttpError(HttpFailure::kPayloadTooLarge, "The request body inflates to more than " +
                                                       std::to_string(cap) + " bytes, the limit.");
  }
  if (!ok) {
    throw Error(ErrorKind::kInvalidArgument,
                "The request body could not be read: it is shorter than its Content-Length, or "
                "its gzip stream is corrupt.");
  }
  call.state.body_bytes = body.size();
  return body;
}

}  // namespace magcal::api::detail
