#pragma once
// The one exception type of magcal for bad input data: a message a station
// operator can act on, and an optional pointer to the offending place.

#include <stdexcept>
#include <string>

namespace magcal {

/// Kinds of failure, mapped to HTTP statuses in exactly one place (api/).
enum class ErrorKind {
  kInvalidArgument,  ///< malformed input (HTTP 400)
  kUnprocessable,    ///< well-formed but unusable input (HTTP 422)
  kNotFound,         ///< the named thing does not exist (HTTP 404)
  kConflict,         ///< the request conflicts with stored state (HTTP 409)
  kUnavailable,      ///< a dependency (database, model file) is not usable (HTTP 503)
  kInternal,         ///< a bug or an unexpected state (HTTP 500)
};

/// Thrown for bad input data. `pointer` is a JSON pointer (RFC 6901) into the
/// request when the failure can be located there, else empty.
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message, std::string pointer = {})
      : std::runtime_error(message), kind_(kind), pointer_(std::move(pointer)) {}

  [[nodiscard]] ErrorKind kind() const noexcept { return kind_; }
  [[nodiscard]] const std::string& pointer() const noexcept { return pointer_; }

 private:
  ErrorKind kind_;
  std::string pointer_;
};

}  // namespace magcal
