#pragma once
// Decimal numbers of the request bodies, scanned once: the digits go into a 64-bit
// mantissa and a power of ten, and the double is formed exactly when both fit a double
// (Clinger's fast path: one correctly rounded multiplication or division of two exact
// doubles, the same double strtod and std::from_chars give). A number the fast path does
// not cover (over 19 significant digits, a mantissa beyond 2^53, a power beyond 10^±22)
// is left to std::from_chars by the callers. Shared by request_json_fast.h and
// request_csv.cc; not installed.

#include <bit>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace magcal::wire::internal {

/// A scanned decimal number: -?digits[.digits][(e|E)[+-]digits], sign not included.
struct DecimalDigits {
  std::uint64_t mantissa = 0;  ///< the digits, when !too_many
  int exponent = 0;            ///< value = mantissa * 10^exponent (fraction digits counted)
  int digits = 0;              ///< digits in the mantissa (leading zeros included)
  bool too_many = false;       ///< over 19 digits (or an exponent of over 6 digits)
  bool integral = true;        ///< no '.' and no exponent
};

inline bool IsDigit(char c) { return static_cast<unsigned char>(c - '0') < 10; }

/// Appends `n` digits of value `value` to `d` (too_many when over 19 digits in all).
[[gnu::always_inline]] inline void AppendDigits(DecimalDigits& d, std::uint64_t value, int n,
                                                bool fraction) {
  static constexpr std::uint64_t kScale[] = {1,      10,      100,      1000,     10000,
                                             100000, 1000000, 10000000, 100000000};
  if (d.digits + n > 19) {
    d.too_many = true;  // the value is left to std::from_chars
    return;
  }
  d.mantissa = d.mantissa * kScale[n] + value;
  d.digits += n;
  if (fraction) d.exponent -= n;
}

/// The first 1 to 8 bytes of `x` (little-endian: the first byte is the first digit), all
/// digits, as a number: the digits are moved to the top and read eight at a time (the
/// bytes moved in are zeros, leading zeros of the number).
[[gnu::always_inline]] inline std::uint64_t DigitsValue(std::uint64_t x, int n) {
  std::uint64_t v = (x - 0x3030303030303030ULL) << (8 * (8 - n));
  v = v * 10 + (v >> 8);
  v = (((v & 0x000000FF000000FFULL) * (100 + (1000000ULL << 32))) +
       (((v >> 16) & 0x000000FF000000FFULL) * (1 + (10000ULL << 32)))) >>
      32;
  return v & 0xFFFFFFFFULL;
}

/// Reads digits from `p` (up to `end`) into `d`; returns the end of the digits.
/// `fraction` counts them as digits after the point. Eight bytes at a time while eight
/// are left (the digits of a run are found with a bit mask), then one at a time.
[[gnu::always_inline]] inline const char* ScanDigits(const char* p, const char* end,
                                                     DecimalDigits& d, bool fraction) {
  if constexpr (std::endian::native == std::endian::little) {
    while (end - p >= 8) {
      std::uint64_t x = 0;
      std::memcpy(&x, p, 8);
      // The high bit of every byte that is not '0'..'9'; the lowest one ends the run.
      const std::uint64_t other =
          ((x + 0x4646464646464646ULL) | (x - 0x3030303030303030ULL)) & 0x8080808080808080ULL;
      const int n = other == 0 ? 8 : std::countr_zero(other) / 8;
      if (n > 0) AppendDigits(d, DigitsValue(x, n), n, fraction);
      p += n;
      if (n < 8) return p;
    }
  }
  for (; p != end && IsDigit(*p); ++p) {
    AppendDigits(d, static_cast<unsigned>(*p - '0'), 1, fraction);
  }
  return p;
}

/// Reads an exponent's digits (after "e", "e+" or "e-") into `d`; returns their end.
inline const char* ScanExponent(const char* p, const char* end, bool negative, DecimalDigits& d) {
  int e = 0;
  for (; p != end && IsDigit(*p); ++p) {
    if (e < 100'000) {
      e = e * 10 + (*p - '0');
    } else {
      d.too_many = true;
    }
  }
  d.exponent += negative ? -e : e;
  return p;
}

/// The double of `d` (negated when `negative`) when the fast path applies.
[[gnu::always_inline]] inline bool ExactDouble(const DecimalDigits& d, bool negative, double& out) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  if (d.too_many || d.mantissa > (std::uint64_t{1} << 53) || d.exponent < -22 || d.exponent > 22) {
    return false;
  }
  const auto m = static_cast<double>(d.mantissa);  // exact: at most 2^53
  const double v = d.exponent < 0 ? m / kPow10[-d.exponent] : m * kPow10[d.exponent];
  out = negative ? -v : v;
  return true;
}

/// The first ',' in [p, end), or end: eight bytes at a time (a cell is a few bytes, shorter
/// than a memchr call pays for).
inline const char* FindComma(const char* p, const char* end) {
  if constexpr (std::endian::native == std::endian::little) {
    while (end - p >= 8) {
      std::uint64_t x = 0;
      std::memcpy(&x, p, 8);
      const std::uint64_t y = x ^ 0x2C2C2C2C2C2C2C2CULL;  // a zero byte for each ','
      // The lowest high bit set marks the first zero byte exactly (later ones may be off).
      const std::uint64_t zero = (y - 0x0101010101010101ULL) & ~y & 0x8080808080808080ULL;
      if (zero != 0) return p + std::countr_zero(zero) / 8;
      p += 8;
    }
  }
  while (p != end && *p != ',') ++p;
  return p;
}

/// The number -?digits[.digits][(e|E)[+-]digits] at `p` (before `end`) into `out`, when the
/// fast path applies; returns its end, or nullptr (not such a number, or not exact: then
/// std::from_chars, which accepts all of these and more, gives the same value).
[[gnu::always_inline]] inline const char* ScanExactDouble(const char* p, const char* end,
                                                          double& out) {
  const bool negative = p != end && *p == '-';
  if (negative) ++p;
  if (p == end || !IsDigit(*p)) return nullptr;
  DecimalDigits d;
  p = ScanDigits(p, end, d, false);
  if (p != end && *p == '.') {
    if (++p == end || !IsDigit(*p)) return nullptr;
    p = ScanDigits(p, end, d, true);
  }
  if (p != end && (*p == 'e' || *p == 'E')) {
    bool negative_exponent = false;
    if (++p != end && (*p == '+' || *p == '-')) negative_exponent = *p++ == '-';
    if (p == end || !IsDigit(*p)) return nullptr;
    p = ScanExponent(p, end, negative_exponent, d);
  }
  return ExactDouble(d, negative, out) ? p : nullptr;
}

/// The double of the whole of `text` when ScanExactDouble reads all of it.
inline bool ParseExactDouble(std::string_view text, double& out) {
  const char* const end = text.data() + text.size();
  return ScanExactDouble(text.data(), end, out) == end;
}

}  // namespace magcal::wire::internal
