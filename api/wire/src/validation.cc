#include "magcal/wire/validation.h"

#include <charconv>
#include <cstdint>
#include <utility>

#include "magcal/common/iso_date.h"

namespace magcal::wire {
namespace {

bool AnyMalformed(const std::vector<FieldError>& errors) {
  for (const auto& e : errors) {
    if (e.malformed) return true;
  }
  return false;
}

std::string Summary(const std::vector<FieldError>& errors, std::size_t omitted) {
  std::string text;
  const std::size_t total = errors.size() + omitted;
  if (errors.empty()) return "The request is invalid.";
  const FieldError& first = errors.front();
  if (!first.pointer.empty()) {
    text = first.pointer + ": ";
  } else if (!first.parameter.empty()) {
    text = "query parameter " + first.parameter + ": ";
  }
  text += first.message;
  if (total > 1) text += " (and " + std::to_string(total - 1) + " more problems)";
  return text;
}

}  // namespace

ValidationError::ValidationError(std::vector<FieldError> errors, std::size_t omitted)
    : magcal::Error(AnyMalformed(errors) ? ErrorKind::kInvalidArgument : ErrorKind::kUnprocessable,
                    Summary(errors, omitted),
                    errors.empty() ? std::string() : errors.front().pointer),
      errors_(std::move(errors)),
      omitted_(omitted) {}

namespace {

/// Cuts `text` to about `max` bytes at a UTF-8 character boundary, marking the cut.
void Bound(std::string& text, std::size_t max) {
  if (text.size() <= max) return;
  std::size_t cut = max;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  text.resize(cut);
  text += "\u2026";
}

}  // namespace

bool IsValidText(std::string_view text, std::size_t max_chars) {
  std::size_t chars = 0;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::uint32_t cp = 0;
    std::size_t len = 0;
    if (c < 0x80) {
      cp = c;
      len = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      cp = c & 0x1Fu;
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      cp = c & 0x0Fu;
      len = 3;
    } else if (c >= 0xF0 && c <= 0xF4) {
      cp = c & 0x07u;
      len = 4;
    } else {
      return false;
    }
    if (i + len > text.size()) return false;
    for (std::size_t k = 1; k < len; ++k) {
      const auto cc = static_cast<unsigned char>(text[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3Fu);
    }
    if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) ||
        (cp >= 0xD800 && cp <= 0xDFFF)) {
      return false;  // overlong form, beyond Unicode, or a surrogate
    }
    if (cp < 0x20 || (cp >= 0x7F && cp <= 0x9F)) return false;  // C0, DEL, C1 controls
    i += len;
    if (++chars > max_chars) return false;
  }
  return chars > 0;
}

void ErrorCollector::Add(FieldError error) {
  ++total_;
  // A message may quote a client's value, a pointer its keys: bound both, so one error
  // list never grows with the body (at most kMaxListedErrors entries of bounded size).
  Bound(error.message, 2 * kMaxQuotedBytes);
  Bound(error.pointer, kMaxQuotedBytes);
  Bound(error.parameter, kMaxQuotedBytes);
  if (error.malformed) {
    // A 400 decides the status, so one must be listed even past the cap.
    if (!any_malformed_ && errors_.size() >= kMaxListedErrors) {
      errors_.back() = std::move(error);
      any_malformed_ = true;
      return;
    }
    any_malformed_ = true;
  }
  if (errors_.size() < kMaxListedErrors) errors_.push_back(std::move(error));
}

void ErrorCollector::Malformed(std::string pointer, std::string message) {
  Add({std::move(pointer), std::move(message), {}, true});
}

void ErrorCollector::Unusable(std::string pointer, std::string message) {
  Add({std::move(pointer), std::move(message), {}, false});
}

void ErrorCollector::Parameter(std::string parameter, std::string message, bool malformed) {
  Add({{}, std::move(message), std::move(parameter), malformed});
}

void ErrorCollector::ThrowIfAny() const {
  if (total_ == 0) return;
  throw ValidationError(errors_, total_ - errors_.size());
}

std::string EscapePointerToken(std::string_view token) {
  std::string out;
  out.reserve(token.size());
  for (char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

bool IsValidSerial(std::string_view serial) {
  if (serial.empty() || serial.size() > 64) return false;
  for (char c : serial) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

void ValidateSerial(std::string_view serial) {
  if (IsValidSerial(serial)) return;
  ErrorCollector errors;
  errors.Parameter("serial",
                   "The serial number must be 1 to 64 characters from A-Z, a-z, 0-9, '.', '_' "
                   "and '-'.",
                   /*malformed=*/true);  // a syntax violation (docs/spec/api.md): 400
  errors.ThrowIfAny();
}

bool IsIsoDateOrTimestamp(std::string_view text) {
  if (ReadIsoDate(text).defect != IsoDateDefect::kNone) return false;
  if (text.size() == 10) return true;
  // YYYY-MM-DDThh:mm:ss[.fff]Z
  int hour = 0;
  int minute = 0;
  int second = 0;
  if (text.size() < 20 || (text[10] != 'T' && text[10] != 't') ||
      !ReadDecimalDigits(text, 11, 2, hour) || text[13] != ':' ||
      !ReadDecimalDigits(text, 14, 2, minute) || text[16] != ':' ||
      !ReadDecimalDigits(text, 17, 2, second)) {
    return false;
  }
  if (hour > 23 || minute > 59 || second > 60) return false;
  std::size_t pos = 19;
  if (text[pos] == '.') {
    ++pos;
    const std::size_t start = pos;
    while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') ++pos;
    if (pos == start) return false;
  }
  return pos + 1 == text.size() && (text[pos] == 'Z' || text[pos] == 'z');
}

}  // namespace magcal::wire
