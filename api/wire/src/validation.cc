#include "magcal/wire/validation.h"

#include <array>
#include <charconv>
#include <utility>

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

void ErrorCollector::Add(FieldError error) {
  ++total_;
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
                   /*malformed=*/true);  // a syntax violation (API.md): 400
  errors.ThrowIfAny();
}

namespace {

bool Digits(std::string_view text, std::size_t pos, std::size_t n, int& value) {
  if (pos + n > text.size()) return false;
  value = 0;
  for (std::size_t i = pos; i < pos + n; ++i) {
    const char c = text[i];
    if (c < '0' || c > '9') return false;
    value = value * 10 + (c - '0');
  }
  return true;
}

bool IsLeap(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

}  // namespace

bool IsIsoDateOrTimestamp(std::string_view text) {
  int year = 0;
  int month = 0;
  int day = 0;
  if (text.size() < 10 || !Digits(text, 0, 4, year) || text[4] != '-' ||
      !Digits(text, 5, 2, month) || text[7] != '-' || !Digits(text, 8, 2, day)) {
    return false;
  }
  static constexpr std::array<int, 12> kDays = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (month < 1 || month > 12) return false;
  const int max_day = kDays[static_cast<std::size_t>(month - 1)] + (month == 2 && IsLeap(year));
  if (day < 1 || day > max_day) return false;
  if (text.size() == 10) return true;
  // YYYY-MM-DDThh:mm:ss[.fff]Z
  int hour = 0;
  int minute = 0;
  int second = 0;
  if (text.size() < 20 || (text[10] != 'T' && text[10] != 't') || !Digits(text, 11, 2, hour) ||
      text[13] != ':' || !Digits(text, 14, 2, minute) || text[16] != ':' ||
      !Digits(text, 17, 2, second)) {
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
