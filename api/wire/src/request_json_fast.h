#pragma once
// The fast path of the JSON body (request_json.cc): one forward scan that calls the same
// SAX handler as nlohmann::json::sax_parse, with the same events in the same order, for
// every body it accepts. It accepts only what nlohmann's parser accepts (RFC 8259, a UTF-8
// byte order mark skipped, no comments) and hands anything it is not sure of back to the
// caller (kFallback: a syntax error, an integer beyond 64 bits, a number beyond a double's
// range or below its smallest normal, ...), which then runs nlohmann's parser over the
// whole body with a fresh handler, so that every error message stays nlohmann's.
//
// Numbers are classified by their text, as nlohmann does: no '.' and no exponent is an
// integer (number_unsigned when >= 0, number_integer when negative), anything else
// number_float. Doubles come from the exact fast path (fast_number.h) or std::from_chars;
// both round correctly, as strtod (nlohmann) does.

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "fast_number.h"

namespace magcal::wire::json_fast {

enum class Outcome {
  kAccepted,  ///< the whole body parsed; the handler accepted every event
  kRefused,   ///< the handler returned false (a cap): parsing stopped there, as nlohmann's does
  kFallback,  ///< not surely valid JSON: parse again with nlohmann (fresh handler)
};

template <class Sax>
class Parser {
 public:
  Parser(std::string_view body, Sax& sax)
      : p_(body.data()), end_(body.data() + body.size()), sax_(sax) {}

  Outcome Run() {
    if (end_ - p_ >= 3 && p_[0] == '\xEF' && p_[1] == '\xBB' && p_[2] == '\xBF') p_ += 3;
    stack_.reserve(64);
    if (!Value()) return outcome_;
    while (!stack_.empty()) {
      if (!AfterValue()) return outcome_;
    }
    SkipSpace();
    return p_ == end_ ? Outcome::kAccepted : Outcome::kFallback;
  }

 private:
  static constexpr char kArray = '[';
  static constexpr char kObject = '{';
  /// A row of more values than any body has columns is left to the events path.
  static constexpr std::size_t kMaxRowValues = 40;

  bool Fail() {
    outcome_ = Outcome::kFallback;
    return false;
  }
  bool Handled(bool accepted) {
    if (!accepted) outcome_ = Outcome::kRefused;
    return accepted;
  }
  void SkipSpace() {
    while (p_ != end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
  }
  bool Literal(std::string_view word) {
    if (static_cast<std::size_t>(end_ - p_) < word.size() ||
        std::string_view(p_, word.size()) != word) {
      return Fail();
    }
    p_ += word.size();
    return true;
  }

  /// One value; a container is opened (its first element follows through AfterValue).
  bool Value() {
    SkipSpace();
    if (p_ == end_) return Fail();
    switch (*p_) {
      case '[':
        if (sax_.at_row()) {
          bool handled = false;
          if (Row(handled)) return handled;
        }
        ++p_;
        if (!Handled(sax_.start_array(static_cast<std::size_t>(-1)))) return false;
        SkipSpace();
        if (p_ != end_ && *p_ == ']') {
          ++p_;
          return Handled(sax_.end_array());
        }
        stack_.push_back(kArray);
        return Value();
      case '{':
        ++p_;
        if (!Handled(sax_.start_object(static_cast<std::size_t>(-1)))) return false;
        SkipSpace();
        if (p_ != end_ && *p_ == '}') {
          ++p_;
          return Handled(sax_.end_object());
        }
        stack_.push_back(kObject);
        return Member();
      case '"':
        return String() && Handled(sax_.string(text_));
      case 't':
        return Literal("true") && Handled(sax_.boolean(true));
      case 'f':
        return Literal("false") && Handled(sax_.boolean(false));
      case 'n':
        return Literal("null") && Handled(sax_.null());
      default:
        return Number();
    }
  }

  /// A member name, its colon and its value (whitespace before the name skipped).
  bool Member() {
    SkipSpace();
    if (p_ == end_ || *p_ != '"') return Fail();
    if (!String() || !Handled(sax_.key(text_))) return false;
    SkipSpace();
    if (p_ == end_ || *p_ != ':') return Fail();
    ++p_;
    return Value();
  }

  /// After a value inside the innermost container: a comma and the next element, or the
  /// container's end.
  bool AfterValue() {
    SkipSpace();
    if (p_ == end_) return Fail();
    const char c = *p_++;
    if (c == ',') return stack_.back() == kArray ? Value() : Member();
    if (c != (stack_.back() == kArray ? ']' : '}')) return Fail();
    const bool array = stack_.back() == kArray;
    stack_.pop_back();
    return Handled(array ? sax_.end_array() : sax_.end_object());
  }

  /// What Scan found at p_.
  enum class Kind { kNone, kUnsigned, kInteger, kDouble };
  struct Scanned {
    std::uint64_t u = 0;
    std::int64_t i = 0;
    double d = 0.0;
  };

  /// One number at p_ into `out` (kNone: not a number nlohmann reads as this one, p_ then
  /// undefined). By reference: a returned struct is copied through the stack, and that
  /// copy, read right after its fields were written, stalled the parse by a fifth.
  [[gnu::always_inline]] Kind Scan(Scanned& out) {
    const char* start = p_;
    const bool negative = p_ != end_ && *p_ == '-';
    if (negative) ++p_;
    internal::DecimalDigits d;
    if (p_ == end_ || !internal::IsDigit(*p_)) return Kind::kNone;
    if (*p_ == '0') {
      ++p_;  // JSON has no leading zeros: "01" is "0" then a syntax error
    } else {
      p_ = internal::ScanDigits(p_, end_, d, false);
    }
    if (p_ != end_ && *p_ == '.') {
      d.integral = false;
      if (++p_ == end_ || !internal::IsDigit(*p_)) return Kind::kNone;
      p_ = internal::ScanDigits(p_, end_, d, true);
    }
    if (p_ != end_ && (*p_ == 'e' || *p_ == 'E')) {
      d.integral = false;
      bool negative_exponent = false;
      if (++p_ != end_ && (*p_ == '+' || *p_ == '-')) negative_exponent = *p_++ == '-';
      if (p_ == end_ || !internal::IsDigit(*p_)) return Kind::kNone;
      p_ = internal::ScanExponent(p_, end_, negative_exponent, d);
    }
    if (d.integral) {
      // number_unsigned for [0, 2^64), number_integer for [-2^63, 0), as nlohmann's
      // strtoull and strtoll; beyond those nlohmann reads a double (kNone: it decides).
      if (!d.too_many && !negative) {
        out.u = d.mantissa;
        return Kind::kUnsigned;
      }
      if (!d.too_many && d.mantissa < (std::uint64_t{1} << 63)) {
        out.i = -static_cast<std::int64_t>(d.mantissa);
        return Kind::kInteger;
      }
      const auto [ptr, ec] =
          negative ? std::from_chars(start, p_, out.i) : std::from_chars(start, p_, out.u);
      if (ec != std::errc() || ptr != p_) return Kind::kNone;
      return negative ? Kind::kInteger : Kind::kUnsigned;
    }
    if (!internal::ExactDouble(d, negative, out.d)) {
      // Out of range (overflow, or an underflow strtod reads as 0): nlohmann decides.
      const auto [ptr, ec] = std::from_chars(start, p_, out.d);
      if (ec != std::errc() || ptr != p_) return Kind::kNone;
    }
    return Kind::kDouble;
  }

  bool Number() {
    Scanned n;
    switch (Scan(n)) {
      case Kind::kUnsigned:
        return Handled(sax_.number_unsigned(n.u));
      case Kind::kInteger:
        return Handled(sax_.number_integer(n.i));
      case Kind::kDouble:
        return Handled(sax_.number_float(n.d, empty_));
      case Kind::kNone:
        break;
    }
    return Fail();
  }

  /// A row of samples.rows that is a flat array of numbers, handed over whole (Sax::AddRow:
  /// the same handler calls as its events). False, with p_ back at the '[', for any other
  /// row: the events path then reads it.
  bool Row(bool& handled) {
    const char* const start = p_;
    double values[kMaxRowValues];
    bool integral[kMaxRowValues];
    std::size_t n = 0;
    ++p_;
    while (n < kMaxRowValues) {
      SkipSpace();
      Scanned v;
      const Kind kind = Scan(v);
      if (kind == Kind::kNone) break;
      integral[n] = kind != Kind::kDouble;
      values[n++] = kind == Kind::kDouble    ? v.d
                    : kind == Kind::kInteger ? static_cast<double>(v.i)
                                             : static_cast<double>(v.u);
      SkipSpace();
      if (p_ == end_) break;
      const char c = *p_++;
      if (c == ']') {
        handled = Handled(sax_.AddRow(values, integral, n));
        return true;
      }
      if (c != ',') break;
    }
    p_ = start;
    return false;
  }

  /// A string from the opening quote into text_ (escapes decoded, UTF-8 checked as
  /// nlohmann checks it).
  bool String() {
    ++p_;
    text_.clear();
    while (true) {
      const char* run = p_;
      while (p_ != end_ && *p_ != '"' && *p_ != '\\' && static_cast<unsigned char>(*p_) >= 0x20 &&
             static_cast<unsigned char>(*p_) < 0x80) {
        ++p_;
      }
      text_.append(run, p_);
      if (p_ == end_) return Fail();
      const auto c = static_cast<unsigned char>(*p_);
      if (c == '"') {
        ++p_;
        return true;
      }
      if (c < 0x20) return Fail();  // a control character must be escaped
      if (c == '\\') {
        if (!Escape()) return false;
      } else if (!Utf8()) {
        return false;
      }
    }
  }

  /// One multi-byte UTF-8 sequence at p_, with the ranges of RFC 3629 (as nlohmann).
  bool Utf8() {
    const auto b = [this](std::ptrdiff_t i) { return static_cast<unsigned char>(p_[i]); };
    const auto in = [&](std::ptrdiff_t i, unsigned lo, unsigned hi) {
      return end_ - p_ > i && b(i) >= lo && b(i) <= hi;
    };
    const unsigned c = b(0);
    int n = 0;
    if (c >= 0xC2 && c <= 0xDF) {
      n = in(1, 0x80, 0xBF) ? 2 : 0;
    } else if (c == 0xE0) {
      n = in(1, 0xA0, 0xBF) && in(2, 0x80, 0xBF) ? 3 : 0;
    } else if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) {
      n = in(1, 0x80, 0xBF) && in(2, 0x80, 0xBF) ? 3 : 0;
    } else if (c == 0xED) {
      n = in(1, 0x80, 0x9F) && in(2, 0x80, 0xBF) ? 3 : 0;
    } else if (c == 0xF0) {
      n = in(1, 0x90, 0xBF) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF) ? 4 : 0;
    } else if (c >= 0xF1 && c <= 0xF3) {
      n = in(1, 0x80, 0xBF) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF) ? 4 : 0;
    } else if (c == 0xF4) {
      n = in(1, 0x80, 0x8F) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF) ? 4 : 0;
    }
    if (n == 0) return Fail();
    text_.append(p_, p_ + n);
    p_ += n;
    return true;
  }

  /// Four hex digits after "\u" at p_.
  bool Hex4(unsigned& code) {
    if (end_ - p_ < 4) return Fail();
    code = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = *p_++;
      unsigned digit = 0;
      if (h >= '0' && h <= '9') {
        digit = static_cast<unsigned>(h - '0');
      } else if (h >= 'a' && h <= 'f') {
        digit = static_cast<unsigned>(h - 'a' + 10);
      } else if (h >= 'A' && h <= 'F') {
        digit = static_cast<unsigned>(h - 'A' + 10);
      } else {
        return Fail();
      }
      code = code * 16 + digit;
    }
    return true;
  }

  /// An escape at p_ (the backslash), decoded into text_.
  bool Escape() {
    if (++p_ == end_) return Fail();
    const char e = *p_++;
    switch (e) {
      case '"':
      case '\\':
      case '/':
        text_ += e;
        return true;
      case 'b':
        text_ += '\b';
        return true;
      case 'f':
        text_ += '\f';
        return true;
      case 'n':
        text_ += '\n';
        return true;
      case 'r':
        text_ += '\r';
        return true;
      case 't':
        text_ += '\t';
        return true;
      case 'u':
        return Unicode();
      default:
        return Fail();
    }
  }

  /// The code point of "\uXXXX" (a surrogate pair in two escapes) as UTF-8 into text_.
  bool Unicode() {
    unsigned code = 0;
    if (!Hex4(code) || (code >= 0xDC00 && code <= 0xDFFF)) return Fail();
    if (code >= 0xD800 && code <= 0xDBFF) {
      unsigned low = 0;
      if (end_ - p_ < 2 || p_[0] != '\\' || p_[1] != 'u') return Fail();
      p_ += 2;
      if (!Hex4(low) || low < 0xDC00 || low > 0xDFFF) return Fail();
      code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
    }
    const auto put = [this](unsigned byte) { text_ += static_cast<char>(byte); };
    if (code < 0x80) {
      put(code);
    } else if (code < 0x800) {
      put(0xC0 | (code >> 6));
      put(0x80 | (code & 0x3F));
    } else if (code < 0x10000) {
      put(0xE0 | (code >> 12));
      put(0x80 | ((code >> 6) & 0x3F));
      put(0x80 | (code & 0x3F));
    } else {
      put(0xF0 | (code >> 18));
      put(0x80 | ((code >> 12) & 0x3F));
      put(0x80 | ((code >> 6) & 0x3F));
      put(0x80 | (code & 0x3F));
    }
    return true;
  }

  const char* p_;
  const char* end_;
  Sax& sax_;
  std::vector<char> stack_;  ///< the open containers, kArray or kObject
  std::string text_;         ///< the current string or member name
  const std::string empty_;  ///< number_float's text (the handler does not read it)
  Outcome outcome_ = Outcome::kFallback;
};

/// Parses `body` into `sax` (see the top of this file).
template <class Sax>
Outcome Parse(std::string_view body, Sax& sax) {
  return Parser<Sax>(body, sax).Run();
}

}  // namespace magcal::wire::json_fast
