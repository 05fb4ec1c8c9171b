#include "magcal/common/digest.h"

#include <gtest/gtest.h>

namespace magcal {
namespace {

// FIPS 180-2 appendix B.1 and the empty-message digest.
TEST(Sha256Hex, MatchesThePublishedTestVectors) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

// FIPS 180-2 appendix B.2 (two blocks), fed in pieces of every size that splits it, and
// a stream used again after its digest.
TEST(Sha256Stream, GivesTheDigestOfWhatWasFedWhateverThePieces) {
  const std::string message = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  const std::string want = "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1";
  for (std::size_t piece = 1; piece <= message.size(); ++piece) {
    Sha256Stream stream;
    for (std::size_t at = 0; at < message.size(); at += piece) {
      stream.Update(std::string_view(message).substr(at, piece));
    }
    EXPECT_EQ(stream.Hex(), want) << "pieces of " << piece;
    stream.Update("abc");
    EXPECT_EQ(stream.Hex(), Sha256Hex("abc"));
  }
  Sha256Stream none;
  EXPECT_EQ(none.Hex(), Sha256Hex(""));
}

TEST(RandomHex, GivesTwoDigitsPerByteAndDiffersBetweenCalls) {
  const std::string a = RandomHex(16), b = RandomHex(16);
  EXPECT_EQ(a.size(), 32U);
  EXPECT_NE(a, b);
}

TEST(ConstantTimeEquals, ComparesContentAndLength) {
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abd"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abcd"));
}

}  // namespace
}  // namespace magcal
