#include "magcal/common/number_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

namespace magcal {
namespace {

// What the callers printed before they shared this module: printf in the C
// locale for the fixed and significant forms.
std::string PrintfF(int precision, double value) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer, "%.*f", precision, value);
  return buffer;
}

std::string PrintfG(int precision, double value) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer, "%.*g", precision, value);
  return buffer;
}

TEST(FormatShortest, GivesTheShortestTextThatParsesBackExactly) {
  EXPECT_EQ(FormatShortest(0.1), "0.1");
  EXPECT_EQ(FormatShortest(48000.0), "48000");
  EXPECT_EQ(FormatShortest(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(FormatShortest(-2.5e-7), "-2.5e-07");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-300.0, 300.0);
  for (int i = 0; i < 2000; ++i) {
    const double x = std::pow(10.0, exponent(rng)) * (i % 2 == 0 ? 1.0 : -1.0);
    EXPECT_EQ(std::stod(FormatShortest(x)), x);
  }
}

// The digests and the wire bodies hash these exact bytes (tests/api/wire pins
// digests computed from them).
TEST(FormatShortest, KeepsTheFormsTheWireAndTheDigestAlwaysHad) {
  EXPECT_EQ(FormatShortest(0.0), "0");
  EXPECT_EQ(FormatShortest(-0.0), "-0");
  EXPECT_EQ(FormatShortest(1e-05), "1e-05");
  EXPECT_EQ(FormatShortest(1e21), "1e+21");
  EXPECT_EQ(FormatShortest(1e20), "1e+20");  // shorter than the 21 digits of fixed
  EXPECT_EQ(FormatShortest(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(FormatShortest(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatShortest(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(FormatShortest(-std::numeric_limits<double>::denorm_min()), "-5e-324");
  EXPECT_EQ(FormatShortest(-std::numeric_limits<double>::min()), "-2.2250738585072014e-308");
}

TEST(AppendShortest, AppendsWhatFormatShortestReturns) {
  std::string line = "1,";
  AppendShortest(line, -0.125);
  AppendShortest(line, 3.0);
  EXPECT_EQ(line, "1,-0.1253");
}

TEST(FormatZeroPadded, PadsToTheWidthAfterTheSignAndNeverCuts) {
  EXPECT_EQ(FormatZeroPadded(7, 2), "07");
  EXPECT_EQ(FormatZeroPadded(2026, 4), "2026");
  EXPECT_EQ(FormatZeroPadded(33, 4), "0033");
  EXPECT_EQ(FormatZeroPadded(123456, 2), "123456");
  EXPECT_EQ(FormatZeroPadded(-7, 3), "-07");
  EXPECT_EQ(FormatZeroPadded(0, 6), "000000");
}

TEST(FormatFixed, WritesWhatPrintfPercentFWrote) {
  EXPECT_EQ(FormatFixed(48123.456, 1), "48123.5");
  EXPECT_EQ(FormatFixed(2.0, 3), "2.000");
  EXPECT_EQ(FormatFixed(0.5, 0), "0");  // ties to even on the binary value, as printf
  EXPECT_EQ(FormatFixed(1.5, 0), "2");
  EXPECT_EQ(FormatFixed(-0.0, 2), "-0.00");
  EXPECT_EQ(FormatFixed(-0.001, 2), "-0.00");
  EXPECT_EQ(FormatFixed(1e21, 0), "1000000000000000000000");
  EXPECT_EQ(FormatFixed(std::numeric_limits<double>::quiet_NaN(), 3), "nan");
  EXPECT_EQ(FormatFixed(-std::numeric_limits<double>::infinity(), 3), "-inf");
  // Longer than any small buffer: 309 digits before the point.
  EXPECT_EQ(FormatFixed(1e308, 2), PrintfF(2, 1e308));
  EXPECT_EQ(FormatFixed(1e308, 2).size(), 312U);
}

TEST(FormatSignificant, WritesWhatPrintfPercentGWrote) {
  EXPECT_EQ(FormatSignificant(0.038123, 2), "0.038");
  EXPECT_EQ(FormatSignificant(1e-05, 3), "1e-05");
  EXPECT_EQ(FormatSignificant(0.000012345, 3), "1.23e-05");
  EXPECT_EQ(FormatSignificant(1234567.0, 3), "1.23e+06");
  EXPECT_EQ(FormatSignificant(100.0, 6), "100");
  EXPECT_EQ(FormatSignificant(1e21, 6), "1e+21");
  EXPECT_EQ(FormatSignificant(-0.0, 4), "-0");
  EXPECT_EQ(FormatSignificant(std::numeric_limits<double>::quiet_NaN(), 6), "nan");
  EXPECT_EQ(FormatSignificant(std::numeric_limits<double>::infinity(), 6), "inf");
}

// Every precision the callers use, over values from tiny to huge and exact
// ties, against the C library the callers used before.
TEST(FormatFixedAndSignificant, AgreeWithPrintfOverManyValues) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> exponent(-12.0, 25.0);
  for (int i = 0; i < 5000; ++i) {
    const double mantissa = (i % 3 == 0) ? std::round(1000.0 * std::pow(10.0, exponent(rng) / 10))
                                         : std::pow(10.0, exponent(rng));
    const double x = (i % 2 == 0 ? 1.0 : -1.0) * mantissa / (i % 5 == 0 ? 8.0 : 1.0);
    for (int p : {0, 1, 2, 3, 4, 6}) {
      ASSERT_EQ(FormatFixed(x, p), PrintfF(p, x)) << x;
      ASSERT_EQ(FormatSignificant(x, p == 0 ? 1 : p), PrintfG(p == 0 ? 1 : p, x)) << x;
    }
  }
}

}  // namespace
}  // namespace magcal
