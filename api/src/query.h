#pragma once
// Strict query-string parsing: unknown or repeated parameters are 400, numbers
// must be whole decimal numbers. Pointers name the parameter ("/latitude_deg").

#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include "magcal/http/httplib.h"

namespace magcal::api::detail {

/// Throws Error(kInvalidArgument) naming the first parameter not in `known`, or one given twice.
void RequireKnownParameters(const httplib::Request& req,
                            std::initializer_list<std::string_view> known);

/// The parameter's text, if present.
std::optional<std::string> Parameter(const httplib::Request& req, std::string_view name);

/// A decimal number (non-finite values such as "nan" or "1e999" are returned as NaN/Inf so the
/// domain check can answer 422). Throws Error(kInvalidArgument, …, "/name") for other text.
double ParseNumberParameter(std::string_view name, const std::string& text, std::string_view unit);

/// An integer in [min, max]. Throws Error(kInvalidArgument) for text or a value out of range.
long long ParseIntegerParameter(std::string_view name, const std::string& text, long long min,
                                long long max);

/// Runs `f`; a magcal::Error it throws whose pointer is "/<name>" is rethrown as a
/// wire::ValidationError naming query parameter <name> (400 or 422 as the kind says),
/// so problems about the query string say "parameter", not "pointer".
template <typename F>
auto WithQueryErrors(F&& f) -> decltype(f());

}  // namespace magcal::api::detail

#include "query_inl.h"  // IWYU pragma: keep
