#include "raw_codec.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <memory>

#include "magcal/common/digest.h"
#include "magcal/store/storage_error.h"

namespace magcal::storage {
namespace {

// zstd level 1, one thread: on the paper protocol's bodies (44 MB of JSON, 2 repetitions)
// it compresses about three times faster than zlib level 1 did, to a 17 % smaller blob, and
// decompresses faster too; its negative levels are no faster here and level 3 is slower and
// larger (tests/benchmarks/storage_benchmark.cc, docs/benchmarks.md).
constexpr int kZstdLevel = 1;

[[noreturn]] void Corrupt(std::string_view calibration_id, const std::string& why) {
  throw store::StorageError(ErrorKind::kInternal,
                            "the stored raw samples of calibration " + std::string(calibration_id) +
                                " are damaged (" + why + "); restore them from a backup",
                            0);
}

void Inflate(std::string& bytes, std::string_view stored, std::size_t size,
             std::string_view calibration_id) {
  bytes.resize(size);
  uLongf len = static_cast<uLongf>(size);
  const int rc =
      uncompress(reinterpret_cast<Bytef*>(bytes.data()), &len,
                 reinterpret_cast<const Bytef*>(stored.data()), static_cast<uLong>(stored.size()));
  if (rc != Z_OK) Corrupt(calibration_id, std::string("zlib: ") + zError(rc));
  bytes.resize(len);
}

void Unzstd(std::string& bytes, std::string_view stored, std::size_t size,
            std::string_view calibration_id) {
  const unsigned long long declared = ZSTD_getFrameContentSize(stored.data(), stored.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) Corrupt(calibration_id, "zstd: not a zstd frame");
  if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != size) {
    Corrupt(calibration_id, "wrong length");
  }
  bytes.resize(size);
  const std::size_t len = ZSTD_decompress(bytes.data(), size, stored.data(), stored.size());
  if (ZSTD_isError(len) != 0) {
    Corrupt(calibration_id, std::string("zstd: ") + ZSTD_getErrorName(len));
  }
  bytes.resize(len);
}

}  // namespace

EncodedRaw EncodeRaw(std::string_view bytes, std::string_view content_encoding,
                     const std::optional<std::string>& sha256_hex) {
  EncodedRaw out;
  out.sha256_hex = sha256_hex ? *sha256_hex : Sha256Hex(bytes);
  const bool already_compressed = !(content_encoding.empty() || content_encoding == "identity");
  if (already_compressed || bytes.size() < 64) return out;

  // The frame is written straight into its string, whose length follows the output 1 MiB
  // at a time within a capacity of the codec's bound. The capacity is address space only:
  // pages are touched as the frame reaches them (about a fourth of the body's), and there is
  // no scratch buffer to copy the frame out of. Faulting that scratch in and copying it cost
  // the encoding thread ~30 ms of a two-repetition POST on this VM (docs/benchmarks.md,
  // "First touches on this VM").
  const std::size_t bound = ZSTD_compressBound(bytes.size());
  const std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> cctx(ZSTD_createCCtx(),
                                                                  &ZSTD_freeCCtx);
  if (!cctx ||
      ZSTD_isError(ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, kZstdLevel)) ||
      ZSTD_isError(ZSTD_CCtx_setPledgedSrcSize(cctx.get(), bytes.size()))) {
    return out;
  }
  std::string frame;
  frame.reserve(bound);
  ZSTD_inBuffer in{bytes.data(), bytes.size(), 0};
  std::size_t written = 0;
  for (;;) {
    frame.resize(std::min(bound, written + (std::size_t{1} << 20)));
    ZSTD_outBuffer dst{frame.data(), frame.size(), written};
    const std::size_t left = ZSTD_compressStream2(cctx.get(), &dst, &in, ZSTD_e_end);
    written = dst.pos;
    if (ZSTD_isError(left) != 0 || written >= bytes.size()) return out;  // stored as sent
    if (left == 0) break;
    if (written == bound) return out;  // cannot happen within the bound; never loop on it
  }
  frame.resize(written);
  out.deflated_bytes = std::move(frame);
  out.deflated = true;
  return out;
}

const EncodedRaw& EncodedOrNow(const store::NewCalibration& calibration, EncodedRaw& scratch) {
  if (calibration.encoded) return *calibration.encoded;
  scratch = EncodeRaw(calibration.samples.bytes, calibration.samples.content_encoding);
  return scratch;
}

std::string DecodeRaw(std::string_view codec, std::string_view stored, std::size_t size,
                      std::string_view sha256_hex, std::string_view calibration_id) {
  std::string bytes;
  if (codec == kCodecIdentity) {
    bytes.assign(stored);
  } else if (codec == kCodecZstd) {
    Unzstd(bytes, stored, size, calibration_id);
  } else if (codec == kCodecZlib) {
    Inflate(bytes, stored, size, calibration_id);
  } else {
    Corrupt(calibration_id, "unknown codec '" + std::string(codec) + "'");
  }
  if (bytes.size() != size) Corrupt(calibration_id, "wrong length");
  if (Sha256Hex(bytes) != sha256_hex) Corrupt(calibration_id, "SHA-256 mismatch");
  return bytes;
}

}  // namespace magcal::storage
