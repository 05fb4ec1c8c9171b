#include "magcal/wire/gzip.h"

#include <zlib.h>

#include <algorithm>
#include <limits>

namespace magcal::wire {
namespace {

// zlib counts in uInt; feed it at most this much per call.
constexpr std::size_t kChunk = std::size_t{1} << 20;

Bytef* InPtr(std::string_view data, std::size_t pos) {
  // zlib's next_in is not const-qualified but never writes through it.
  return reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + pos));
}

}  // namespace

bool LooksLikeGzip(std::string_view data) {
  return data.size() >= 2 && static_cast<unsigned char>(data[0]) == 0x1f &&
         static_cast<unsigned char>(data[1]) == 0x8b;
}

std::string GzipCompress(std::string_view data, int level) {
  z_stream stream{};
  // windowBits 15 + 16 selects the gzip wrapper.
  if (deflateInit2(&stream, std::clamp(level, 1, 9), Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) !=
      Z_OK) {
    throw magcal::Error(ErrorKind::kInternal, "zlib could not start a gzip compressor.");
  }
  std::string out;
  out.resize(deflateBound(&stream, static_cast<uLong>(data.size())) + 64);
  std::size_t in_pos = 0;
  int rc = Z_OK;
  do {
    const std::size_t in_now = std::min(kChunk, data.size() - in_pos);
    stream.next_in = InPtr(data, in_pos);
    stream.avail_in = static_cast<uInt>(in_now);
    in_pos += in_now;
    const int flush = in_pos == data.size() ? Z_FINISH : Z_NO_FLUSH;
    do {
      if (stream.total_out == out.size()) out.resize(out.size() * 2);
      const std::size_t out_pos = stream.total_out;
      stream.next_out = reinterpret_cast<Bytef*>(out.data() + out_pos);
      stream.avail_out = static_cast<uInt>(std::min(kChunk, out.size() - out_pos));
      rc = deflate(&stream, flush);
    } while (stream.avail_out == 0 || (flush == Z_FINISH && rc == Z_OK));
  } while (in_pos < data.size() && rc != Z_STREAM_ERROR);
  const std::size_t total = stream.total_out;
  deflateEnd(&stream);
  if (rc != Z_STREAM_END) {
    throw magcal::Error(ErrorKind::kInternal, "zlib failed to gzip-compress the data.");
  }
  out.resize(total);
  return out;
}

std::string GzipDecompress(std::string_view data, std::size_t max_output_bytes) {
  if (data.empty()) throw GzipError("The gzip body is empty.", false);
  if (!LooksLikeGzip(data)) {
    throw GzipError(
        "The body is declared gzip-encoded but does not start with the gzip magic bytes.", false);
  }
  std::string out;
  out.resize(std::min<std::size_t>(std::max<std::size_t>(data.size() * 4, 4096), max_output_bytes));
  std::size_t in_pos = 0;
  std::size_t out_pos = 0;
  // One loop per gzip member (RFC 1952 allows concatenated members).
  while (in_pos < data.size()) {
    z_stream stream{};
    if (inflateInit2(&stream, 15 + 16) != Z_OK) {
      throw magcal::Error(ErrorKind::kInternal, "zlib could not start a gzip decompressor.");
    }
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
      if (stream.avail_in == 0) {
        if (in_pos == data.size()) {
          inflateEnd(&stream);
          throw GzipError("The gzip body is truncated: the compressed stream ends early.", false);
        }
        const std::size_t in_now = std::min(kChunk, data.size() - in_pos);
        stream.next_in = InPtr(data, in_pos);
        stream.avail_in = static_cast<uInt>(in_now);
        in_pos += in_now;
      }
      if (out_pos == out.size()) {
        if (out.size() >= max_output_bytes) {
          inflateEnd(&stream);
          throw GzipError("The gzip body decompresses to more than " +
                              std::to_string(max_output_bytes) + " bytes, the server's limit.",
                          true);
        }
        out.resize(std::min(out.size() * 2, max_output_bytes));
      }
      stream.next_out = reinterpret_cast<Bytef*>(out.data() + out_pos);
      stream.avail_out = static_cast<uInt>(std::min(kChunk, out.size() - out_pos));
      const uInt avail_before = stream.avail_out;
      rc = inflate(&stream, Z_NO_FLUSH);
      out_pos += avail_before - stream.avail_out;
      if (rc == Z_NEED_DICT || rc == Z_DATA_ERROR || rc == Z_MEM_ERROR || rc == Z_STREAM_ERROR) {
        const std::string why = stream.msg != nullptr ? stream.msg : "invalid data";
        inflateEnd(&stream);
        throw GzipError("The gzip body is corrupt (" + why + ").", false);
      }
    }
    // Return the unread part of the last chunk.
    in_pos -= stream.avail_in;
    inflateEnd(&stream);
    // Trailing zero padding is tolerated (some tools emit it); anything else must be a member.
    if (in_pos < data.size() && !LooksLikeGzip(data.substr(in_pos))) {
      if (data.substr(in_pos).find_first_not_of('\0') == std::string_view::npos) break;
      throw GzipError("The gzip body has trailing data after the compressed stream.", false);
    }
  }
  out.resize(out_pos);
  return out;
}

}  // namespace magcal::wire
