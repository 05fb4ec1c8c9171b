#pragma once
// The one place where a number becomes text. Every wire body, CSV file,
// digest input, log line and sentence formats its numbers here, so that one
// value always reads the same wherever it appears; the forms are fixed by
// what those outputs already carry (a changed byte would change a digest).

#include <string>

namespace magcal {

/// The shortest text that parses back to exactly `value` (std::to_chars
/// without a precision, independent of the locale): 0.1 → "0.1", −0 → "-0",
/// 1e-5 → "1e-05", 1e21 → "1e+21", NaN → "nan", ±∞ → "inf" / "-inf".
/// The canonical parameter-set digest hashes this form.
std::string FormatShortest(double value);

/// Appends FormatShortest(value) to `out` without a temporary string (the
/// CSV writers call it once per cell).
void AppendShortest(std::string& out, double value);

/// `decimals` digits after the point, as printf "%.*f" gives it in the C
/// locale (and independent of the locale): correctly rounded from the binary
/// value, −0.0 and values that round to zero from below keep their sign
/// ("-0.00"), NaN → "nan", ∞ → "inf".
std::string FormatFixed(double value, int decimals);

/// `digits` significant digits, as printf "%.*g" gives it: fixed or
/// exponent form, whichever is shorter, trailing zeros removed
/// (0.000012345 at 3 → "1.23e-05", 1234567 at 3 → "1.23e+06").
std::string FormatSignificant(double value, int digits);

/// An integer with leading zeros to at least `width` characters, as printf
/// "%0*lld" gives it (7 at 2 → "07", −7 at 3 → "-07"); for dates and times.
std::string FormatZeroPadded(long long value, int width);

}  // namespace magcal
