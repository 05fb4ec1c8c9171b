#include "magcal/store/timestamp.h"

#include <gtest/gtest.h>

namespace magcal::store {
namespace {

TEST(Timestamp, FormatsWholeSecondsAndMicrosecondsInUtc) {
  EXPECT_EQ(FormatTimestamp(FromUnixMicros(0)), "1970-01-01T00:00:00Z");
  // 2026-12-13T08:00:00Z = 1797148800 s (days from 1970: 20800).
  EXPECT_EQ(FormatTimestamp(FromUnixMicros(1797148800LL * 1000000 + 123456)),
            "2026-12-13T08:00:00.123456Z");
  EXPECT_EQ(FormatTimestamp(FromUnixMicros(951782400LL * 1000000)), "2000-02-29T00:00:00Z");
}

TEST(Timestamp, ParsesDatesTimesFractionsAndOffsets) {
  EXPECT_EQ(ParseTimestamp("2026-12-13T08:00:00Z"), FromUnixMicros(1797148800LL * 1000000));
  EXPECT_EQ(ParseTimestamp("2026-12-13"), FromUnixMicros(1797120000LL * 1000000));
  EXPECT_EQ(ParseTimestamp("2026-12-13T08:00:00.5Z"),
            FromUnixMicros(1797148800LL * 1000000 + 500000));
  EXPECT_EQ(ParseTimestamp("2026-12-13T08:00:00.123456789Z"),
            FromUnixMicros(1797148800LL * 1000000 + 123456));
  EXPECT_EQ(ParseTimestamp("2026-12-13T10:30:00+02:30"), ParseTimestamp("2026-12-13T08:00:00Z"));
  EXPECT_EQ(ParseTimestamp("2026-12-13T05:00:00-03:00"), ParseTimestamp("2026-12-13T08:00:00Z"));
}

TEST(Timestamp, RoundTripsThroughText) {
  for (std::int64_t us : {0LL, 1LL, 999999LL, 1797148800123456LL, 4102444799999999LL}) {
    EXPECT_EQ(ParseTimestamp(FormatTimestamp(FromUnixMicros(us))), FromUnixMicros(us)) << us;
  }
}

TEST(Timestamp, RejectsMalformedOrImpossibleText) {
  for (const char* bad :
       {"", "2026", "2026-13-01", "2026-02-30", "2026-12-13T24:00:00Z", "2026-12-13T08:00:00",
        "2026-12-13 08:00:00Z", "2026-12-13T08:00Z", "2026-12-13T08:00:00.Z",
        "2026-12-13T08:00:00+0200", "2026-12-13T08:00:00Zjunk", "x026-12-13"}) {
    EXPECT_FALSE(ParseTimestamp(bad)) << bad;
  }
}

}  // namespace
}  // namespace magcal::store
