// The raw-sample codec (storage/src/raw_codec.h) on its own: new bodies become one zstd frame
// that restores byte for byte with its SHA-256; rows deflated with zlib by earlier versions
// (schema version 2 and before) restore as well; damage of either kind is reported, never
// served.

#include "raw_codec.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include "magcal/common/digest.h"
#include "magcal/store/storage_error.h"
#include "store_test_util.h"

namespace magcal::storage {
namespace {

// What EncodeRaw wrote up to schema version 2: zlib format, level 1.
std::string OldZlib(std::string_view bytes) {
  uLongf len = compressBound(static_cast<uLong>(bytes.size()));
  std::string out(len, '\0');
  EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(out.data()), &len,
                      reinterpret_cast<const Bytef*>(bytes.data()),
                      static_cast<uLong>(bytes.size()), Z_BEST_SPEED),
            Z_OK);
  out.resize(len);
  return out;
}

// The message of the StorageError `decode` throws ("" if it throws none).
template <typename F>
std::string DamageOf(F decode) {
  try {
    decode();
  } catch (const store::StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInternal);
    return e.what();
  }
  return "";
}

TEST(RawCodec, NewBodiesAreOneZstdFrameThatRestoresByteIdenticalWithItsSha256) {
  const std::string body = testing::SampleCsv(7, 20000);
  const EncodedRaw raw = EncodeRaw(body, "");
  ASSERT_TRUE(raw.deflated);
  EXPECT_EQ(CodecOf(raw), "zstd");
  EXPECT_EQ(raw.sha256_hex, Sha256Hex(body));
  ASSERT_GE(raw.deflated_bytes.size(), 4u);
  EXPECT_EQ(raw.deflated_bytes.substr(0, 4), std::string("\x28\xb5\x2f\xfd", 4));  // RFC 8878
  EXPECT_LT(raw.deflated_bytes.size(), body.size() / 3);
  const std::string back =
      DecodeRaw(kCodecZstd, raw.deflated_bytes, body.size(), raw.sha256_hex, "c1");
  EXPECT_TRUE(back == body);
  EXPECT_EQ(Sha256Hex(back), Sha256Hex(body));
}

TEST(RawCodec, CompressedOrTinyBodiesAreKeptAsReceived) {
  const std::string body = testing::SampleCsv(1, 100);
  for (const char* encoding : {"gzip", "br"}) {
    const EncodedRaw raw = EncodeRaw(body, encoding);
    EXPECT_FALSE(raw.deflated) << encoding;
    EXPECT_EQ(CodecOf(raw), "identity");
  }
  EXPECT_FALSE(EncodeRaw("segment,vx\n0,2.5\n", "").deflated);
  EXPECT_EQ(DecodeRaw(kCodecIdentity, body, body.size(), Sha256Hex(body), "c1"), body);
  EXPECT_EQ(DecodeRaw(kCodecIdentity, "", 0, Sha256Hex(""), "c1"), "");
}

TEST(RawCodec, ZlibRowsOfEarlierVersionsStillRestoreByteIdentical) {
  for (const std::string& body : {testing::SampleCsv(3, 5000), std::string(1, '\0')}) {
    const std::string stored = OldZlib(body);
    EXPECT_TRUE(DecodeRaw(kCodecZlib, stored, body.size(), Sha256Hex(body), "c1") == body);
  }
}

TEST(RawCodec, DamagedZstdBlobsAreReportedNotServed) {
  const std::string body = testing::SampleCsv(5, 20000);
  const EncodedRaw raw = EncodeRaw(body, "");
  ASSERT_TRUE(raw.deflated);
  const std::string& good = raw.deflated_bytes;
  const auto decode = [&](const std::string& stored, std::size_t size) {
    return DamageOf([&] { (void)DecodeRaw(kCodecZstd, stored, size, raw.sha256_hex, "c-9"); });
  };
  std::string flipped = good;
  for (std::size_t i = 16; i < flipped.size(); i += flipped.size() / 7) flipped[i] ^= 0x5a;
  std::string bad_magic = good;
  bad_magic[0] = 'x';
  for (const auto& [name, what] : std::vector<std::pair<std::string, std::string>>{
           {"flipped bytes", decode(flipped, body.size())},
           {"truncated", decode(good.substr(0, good.size() / 2), body.size())},
           {"not a frame", decode(bad_magic, body.size())},
           {"empty blob", decode("", body.size())},
           {"size column differs", decode(good, body.size() - 1)}}) {
    EXPECT_NE(what.find("the stored raw samples of calibration c-9 are damaged"), std::string::npos)
        << name << ": " << what;
    EXPECT_NE(what.find("restore them from a backup"), std::string::npos) << name;
  }
  EXPECT_NE(decode(bad_magic, body.size()).find("zstd: not a zstd frame"), std::string::npos);
  // A whole frame of other bytes: only the SHA-256 can tell.
  const std::string other = EncodeRaw(testing::SampleCsv(6, 20000), "").deflated_bytes;
  EXPECT_NE(decode(other, body.size()).find("damaged"), std::string::npos);
  EXPECT_NE(DamageOf([&] {
              (void)DecodeRaw(kCodecZstd, good, body.size(), Sha256Hex("x"), "c");
            }).find("SHA-256 mismatch"),
            std::string::npos);
}

TEST(RawCodec, DamagedZlibBlobsAndUnknownCodecsAreReported) {
  const std::string body = testing::SampleCsv(3, 5000);
  std::string stored = OldZlib(body);
  stored[stored.size() / 2] ^= 0x5a;
  EXPECT_NE(DamageOf([&] {
              (void)DecodeRaw(kCodecZlib, stored, body.size(), Sha256Hex(body), "c-1");
            }).find("are damaged"),
            std::string::npos);
  const std::string what =
      DamageOf([&] { (void)DecodeRaw("lz4", body, body.size(), Sha256Hex(body), "c-2"); });
  EXPECT_NE(what.find("unknown codec 'lz4'"), std::string::npos) << what;
}

}  // namespace
}  // namespace magcal::storage
