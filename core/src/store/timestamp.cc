#include "magcal/store/timestamp.h"

#include "magcal/common/iso_date.h"
#include "magcal/common/number_format.h"

namespace magcal::store {
namespace {

using std::chrono::days;
using std::chrono::microseconds;

}  // namespace

Timestamp Now() { return std::chrono::floor<microseconds>(std::chrono::system_clock::now()); }

std::string FormatTimestamp(Timestamp t) {
  const auto day = std::chrono::floor<days>(t);
  const std::chrono::year_month_day ymd{day};
  const std::chrono::hh_mm_ss<microseconds> hms{t - day};
  std::string out = FormatIsoDate(ymd) + "T" + FormatZeroPadded(hms.hours().count(), 2) + ":" +
                    FormatZeroPadded(hms.minutes().count(), 2) + ":" +
                    FormatZeroPadded(hms.seconds().count(), 2);
  const long long frac = hms.subseconds().count();
  // Appended piecewise: GCC 12 at -O3 warns on `"." + …` here (-Wrestrict, a false positive).
  if (frac != 0) {
    out += '.';
    out += FormatZeroPadded(frac, 6);
  }
  out += 'Z';
  return out;
}

std::optional<Timestamp> ParseTimestamp(std::string_view s) {
  const IsoDate date = ReadIsoDate(s);
  if (date.defect != IsoDateDefect::kNone) return std::nullopt;
  const Timestamp midnight{std::chrono::sys_days{date.date}};
  if (s.size() == 10) return midnight;

  int h = 0, mi = 0, sec = 0;
  if (s.size() < 20 || (s[10] != 'T' && s[10] != 't') || !ReadDecimalDigits(s, 11, 2, h) ||
      s[13] != ':' || !ReadDecimalDigits(s, 14, 2, mi) || s[16] != ':' ||
      !ReadDecimalDigits(s, 17, 2, sec)) {
    return std::nullopt;
  }
  if (h > 23 || mi > 59 || sec > 59) return std::nullopt;
  std::size_t pos = 19;
  long long frac_us = 0;
  if (s[pos] == '.') {
    ++pos;
    std::size_t digits = 0;
    while (pos < s.size() && s[pos] >= '0' && s[pos] <= '9') {
      if (digits < 6) frac_us = frac_us * 10 + (s[pos] - '0');
      ++digits;
      ++pos;
    }
    if (digits == 0 || digits > 9) return std::nullopt;
    for (std::size_t i = digits; i < 6; ++i) frac_us *= 10;
  }
  long long offset_min = 0;
  if (pos < s.size() && (s[pos] == 'Z' || s[pos] == 'z') && pos + 1 == s.size()) {
    offset_min = 0;
  } else if (pos + 6 == s.size() && (s[pos] == '+' || s[pos] == '-') && s[pos + 3] == ':') {
    int oh = 0, om = 0;
    if (!ReadDecimalDigits(s, pos + 1, 2, oh) || !ReadDecimalDigits(s, pos + 4, 2, om) || oh > 23 ||
        om > 59) {
      return std::nullopt;
    }
    offset_min = (s[pos] == '+' ? 1 : -1) * (oh * 60LL + om);
  } else {
    return std::nullopt;
  }
  return midnight + std::chrono::hours(h) + std::chrono::minutes(mi) + std::chrono::seconds(sec) +
         microseconds(frac_us) - std::chrono::minutes(offset_min);
}

}  // namespace magcal::store
