#include "raw_codec.h"

#include <zlib.h>

#include "magcal/common/digest.h"
#include "magcal/store/storage_error.h"

namespace magcal::storage {
namespace {

// Level 1: on sample tables it already gets most of the gain of level 6 at a fraction of
// the time, and storing must stay fast for a 25 MB protocol (docs/benchmarks.md).
constexpr int kDeflateLevel = Z_BEST_SPEED;

[[noreturn]] void Corrupt(std::string_view calibration_id, const std::string& why) {
  throw store::StorageError(ErrorKind::kInternal,
                            "the stored raw samples of calibration " + std::string(calibration_id) +
                                " are damaged (" + why + "); restore them from a backup",
                            0);
}

}  // namespace

EncodedRaw EncodeRaw(std::string_view bytes, std::string_view content_encoding) {
  EncodedRaw out;
  out.sha256_hex = Sha256Hex(bytes);
  const bool already_compressed = !(content_encoding.empty() || content_encoding == "identity");
  if (already_compressed || bytes.size() < 64) return out;

  uLongf len = compressBound(static_cast<uLong>(bytes.size()));
  out.deflated_bytes.resize(len);
  const int rc = compress2(reinterpret_cast<Bytef*>(out.deflated_bytes.data()), &len,
                           reinterpret_cast<const Bytef*>(bytes.data()),
                           static_cast<uLong>(bytes.size()), kDeflateLevel);
  if (rc != Z_OK || len >= bytes.size()) {
    out.deflated_bytes.clear();
    return out;
  }
  out.deflated_bytes.resize(len);
  out.deflated = true;
  return out;
}

const EncodedRaw& EncodedOrNow(const store::NewCalibration& calibration, EncodedRaw& scratch) {
  if (calibration.encoded) return *calibration.encoded;
  scratch = EncodeRaw(calibration.samples.bytes, calibration.samples.content_encoding);
  return scratch;
}

std::string DecodeRaw(bool deflated, std::string_view stored, std::size_t size,
                      std::string_view sha256_hex, std::string_view calibration_id) {
  std::string bytes;
  if (!deflated) {
    bytes.assign(stored);
  } else {
    bytes.resize(size);
    uLongf len = static_cast<uLongf>(size);
    const int rc = uncompress(reinterpret_cast<Bytef*>(bytes.data()), &len,
                              reinterpret_cast<const Bytef*>(stored.data()),
                              static_cast<uLong>(stored.size()));
    if (rc != Z_OK) Corrupt(calibration_id, std::string("zlib: ") + zError(rc));
    bytes.resize(len);
  }
  if (bytes.size() != size) Corrupt(calibration_id, "wrong length");
  if (Sha256Hex(bytes) != sha256_hex) Corrupt(calibration_id, "SHA-256 mismatch");
  return bytes;
}

}  // namespace magcal::storage
