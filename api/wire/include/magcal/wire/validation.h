#pragma once
// Validation errors of the wire schema: every problem of a request body is
// collected (not only the first) as {pointer, message} and thrown at once as
// one ValidationError, which is a magcal::Error so the API maps it to an HTTP
// status in its one error-mapping place like every other bad-input failure.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/common/error.h"

namespace magcal::wire {

/// One problem of a request. `pointer` is an RFC 6901 JSON pointer into the
/// body ("/samples/rows/17/4"); for a CSV body it points into the equivalent
/// JSON document (row = 0-based data row, column = 0-based column of the
/// header). `parameter` names the query parameter when the problem is in the
/// query string (then `pointer` is empty).
struct FieldError {
  std::string pointer;
  std::string message;
  std::string parameter;
  bool malformed = false;  ///< true: 400 (syntax, types, shape); false: 422 (unusable values)

  friend bool operator==(const FieldError&, const FieldError&) = default;
};

/// At most this many errors are listed; the rest are only counted.
inline constexpr std::size_t kMaxListedErrors = 50;

/// All problems of one request. kind() is ErrorKind::kInvalidArgument (400)
/// when any problem is malformed, else ErrorKind::kUnprocessable (422).
/// what() is a sentence summarising the first problem and the count;
/// pointer() is the first problem's pointer.
class ValidationError : public magcal::Error {
 public:
  /// `errors` must not be empty; `omitted` = problems found beyond the listed ones.
  ValidationError(std::vector<FieldError> errors, std::size_t omitted);

  [[nodiscard]] const std::vector<FieldError>& errors() const noexcept { return errors_; }
  /// Problems found but not listed (beyond kMaxListedErrors).
  [[nodiscard]] std::size_t omitted() const noexcept { return omitted_; }
  [[nodiscard]] bool malformed() const noexcept { return kind() == ErrorKind::kInvalidArgument; }

 private:
  std::vector<FieldError> errors_;
  std::size_t omitted_;
};

/// Collects problems while parsing; Throw() raises them as one ValidationError.
class ErrorCollector {
 public:
  /// A 400 problem (syntax, type, shape, unknown names of columns/keys).
  void Malformed(std::string pointer, std::string message);
  /// A 422 problem (well-formed but unusable value).
  void Unusable(std::string pointer, std::string message);
  /// A problem in a query parameter (`parameter` = its name).
  void Parameter(std::string parameter, std::string message, bool malformed);
  void Add(FieldError error);

  [[nodiscard]] bool empty() const noexcept { return total_ == 0; }
  [[nodiscard]] std::size_t count() const noexcept { return total_; }
  [[nodiscard]] bool any_malformed() const noexcept { return any_malformed_; }
  /// Throws the collected problems as one ValidationError, if there are any.
  void ThrowIfAny() const;

 private:
  std::vector<FieldError> errors_;
  std::size_t total_ = 0;
  bool any_malformed_ = false;
};

/// The station id's limit in characters (Unicode code points).
inline constexpr std::size_t kMaxStationIdChars = 128;

/// One rule for every free-text field, JSON or CSV alike: valid UTF-8 (no overlong forms,
/// no surrogates), no control characters (C0, DEL, C1), 1 to `max_chars` code points.
bool IsValidText(std::string_view text, std::size_t max_chars);

/// At most this many bytes of a client's value are quoted in an error message or pointer;
/// longer ones are cut (at a character boundary) and marked with "…".
inline constexpr std::size_t kMaxQuotedBytes = 200;

/// RFC 6901 escaping of one reference token ("~" -> "~0", "/" -> "~1").
std::string EscapePointerToken(std::string_view token);

/// docs/spec/api.md serial numbers: [A-Za-z0-9._-]{1,64}.
bool IsValidSerial(std::string_view serial);
/// Throws ValidationError (422, parameter "serial") naming the rule when the serial is invalid.
void ValidateSerial(std::string_view serial);

/// An ISO 8601 date "YYYY-MM-DD" or a UTC timestamp "YYYY-MM-DDThh:mm:ss[.fff]Z"
/// with a valid calendar day (no range check against any field model).
bool IsIsoDateOrTimestamp(std::string_view text);

}  // namespace magcal::wire
