#include "magcal/wire/gzip.h"

#include <gtest/gtest.h>

#include <string>

namespace magcal::wire {
namespace {

std::string SomeText(std::size_t n) {
  std::string s;
  s.reserve(n);
  unsigned x = 12345;
  while (s.size() < n) {
    x = x * 1103515245U + 12345U;
    s += static_cast<char>('0' + (x >> 16) % 10);
    if ((x >> 8) % 7 == 0) s += ',';
  }
  return s;
}

TEST(Gzip, RoundTripsData) {
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}, std::size_t{3} << 20}) {
    const std::string data = SomeText(n);
    const std::string packed = GzipCompress(data);
    EXPECT_TRUE(LooksLikeGzip(packed));
    EXPECT_EQ(GzipDecompress(packed, data.size() + 1), data);
  }
}

TEST(Gzip, DecompressesConcatenatedMembers) {
  EXPECT_EQ(GzipDecompress(GzipCompress("abc") + GzipCompress("def"), 100), "abcdef");
}

TEST(Gzip, RefusesABombPastTheCap) {
  // 64 MiB of zeros compress to ~64 KiB; the cap of 1 MiB must stop it early.
  const std::string bomb = GzipCompress(std::string(std::size_t{64} << 20, '\0'), 9);
  ASSERT_LT(bomb.size(), std::size_t{200} << 10);
  try {
    (void)GzipDecompress(bomb, std::size_t{1} << 20);
    FAIL() << "a gzip bomb was decompressed";
  } catch (const GzipError& e) {
    EXPECT_TRUE(e.too_large());
    EXPECT_NE(std::string(e.what()).find("1048576"), std::string::npos) << e.what();
  }
}

TEST(Gzip, AcceptsOutputExactlyAtTheCap) {
  const std::string data(5000, 'x');
  EXPECT_EQ(GzipDecompress(GzipCompress(data), 5000), data);
  EXPECT_THROW((void)GzipDecompress(GzipCompress(data), 4999), GzipError);
}

void ExpectCorrupt(const std::string& data) {
  try {
    (void)GzipDecompress(data, 1 << 20);
    FAIL() << "corrupt gzip accepted";
  } catch (const GzipError& e) {
    EXPECT_FALSE(e.too_large());
    EXPECT_GT(std::string(e.what()).size(), 20U);
  }
}

TEST(Gzip, RefusesCorruptTruncatedAndTrailingInput) {
  const std::string packed = GzipCompress(SomeText(10000));
  ExpectCorrupt("");
  ExpectCorrupt("plain text");
  ExpectCorrupt(packed.substr(0, packed.size() / 2));
  ExpectCorrupt(packed.substr(0, packed.size() - 4));  // CRC present, length missing
  std::string flipped = packed;
  flipped[packed.size() / 2] = static_cast<char>(flipped[packed.size() / 2] ^ 0x55);
  ExpectCorrupt(flipped);
  std::string bad_crc = packed;
  bad_crc[packed.size() - 6] = static_cast<char>(bad_crc[packed.size() - 6] ^ 0x01);
  ExpectCorrupt(bad_crc);
  ExpectCorrupt(packed + "garbage");
}

}  // namespace
}  // namespace magcal::wire
