#include "magcal/common/number_format.h"

#include <array>
#include <charconv>
#include <system_error>

namespace magcal {
namespace {

// std::to_chars with a precision writes what printf writes for that
// conversion in the C locale (C++17 [charconv.to.chars]), without printf's
// locale or a format string. The buffer grows because "%.*f" of 1e308 needs
// more than 300 characters.
std::string ToChars(double value, std::chars_format format, int precision) {
  std::string out(64, '\0');
  for (;;) {
    const auto result =
        std::to_chars(out.data(), out.data() + out.size(), value, format, precision);
    if (result.ec == std::errc()) {
      out.resize(static_cast<std::size_t>(result.ptr - out.data()));
      return out;
    }
    out.resize(2 * out.size());
  }
}

}  // namespace

void AppendShortest(std::string& out, double value) {
  // 24 characters hold the longest shortest form ("-2.2250738585072014e-308").
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

std::string FormatShortest(double value) {
  std::string out;
  AppendShortest(out, value);
  return out;
}

std::string FormatFixed(double value, int decimals) {
  return ToChars(value, std::chars_format::fixed, decimals);
}

std::string FormatSignificant(double value, int digits) {
  return ToChars(value, std::chars_format::general, digits);
}

std::string FormatZeroPadded(long long value, int width) {
  std::string digits = std::to_string(value);
  const std::size_t sign = value < 0 ? 1 : 0;
  const auto wanted = static_cast<std::size_t>(width > 0 ? width : 0);
  if (digits.size() < wanted) digits.insert(sign, wanted - digits.size(), '0');
  return digits;
}

}  // namespace magcal
