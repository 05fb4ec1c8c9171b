// Parsing of the wire inputs of the site field: model names and ISO 8601 dates.

#include <array>
#include <chrono>
#include <string>
#include <string_view>

#include "magcal/common/error.h"
#include "magcal/common/iso_date.h"
#include "magcal/geomag/field_model.h"

namespace magcal {
namespace {

constexpr std::array<std::string_view, 3> kNames = {"igrf14", "igrf13", "wmm2025"};
constexpr std::array<std::string_view, 12> kMonthNames = {
    "January", "February", "March",     "April",   "May",      "June",
    "July",    "August",   "September", "October", "November", "December"};

[[noreturn]] void DateError(std::string_view text, const std::string& why) {
  throw Error(ErrorKind::kInvalidArgument, "date \"" + std::string(text) + "\" " + why, "/date");
}

[[noreturn]] void Malformed(std::string_view text) {
  DateError(text,
            "is not an ISO 8601 date: write YYYY-MM-DD or a UTC timestamp YYYY-MM-DDTHH:MM:SSZ.");
}

}  // namespace

std::string_view GeomagModelName(GeomagModelId id) { return kNames[static_cast<std::size_t>(id)]; }

GeomagModelId ParseGeomagModelName(std::string_view name) {
  for (GeomagModelId id : kAllGeomagModels) {
    if (name == GeomagModelName(id)) return id;
  }
  throw Error(ErrorKind::kInvalidArgument,
              "model \"" + std::string(name) +
                  "\" is not a known geomagnetic model; accepted names are igrf14, igrf13, "
                  "wmm2025.",
              "/model");
}

double DecimalYearFromIsoDate(std::string_view text) {
  const IsoDate parsed = ReadIsoDate(text);
  if (parsed.defect == IsoDateDefect::kMalformed) Malformed(text);
  double seconds_of_day = 0.0;
  if (text.size() > 10) {
    int hour = 0;
    int minute = 0;
    int second = 0;
    if (text.size() < 19 || (text[10] != 'T' && text[10] != 't') ||
        !ReadDecimalDigits(text, 11, 2, hour) || text[13] != ':' ||
        !ReadDecimalDigits(text, 14, 2, minute) || text[16] != ':' ||
        !ReadDecimalDigits(text, 17, 2, second)) {
      Malformed(text);
    }
    std::size_t pos = 19;
    double fraction = 0.0;
    if (pos < text.size() && text[pos] == '.') {
      double scale = 0.1;
      ++pos;
      const std::size_t first = pos;
      while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') {
        fraction += scale * (text[pos] - '0');
        scale /= 10.0;
        ++pos;
      }
      if (pos == first) Malformed(text);
    }
    if (pos + 1 != text.size() || (text[pos] != 'Z' && text[pos] != 'z')) {
      DateError(text,
                "must be in UTC: end the timestamp with Z (YYYY-MM-DDTHH:MM:SSZ); offsets such "
                "as +08:00 are not accepted.");
    }
    if (hour > 23 || minute > 59 || second > 59) {
      DateError(text, "has no such time of day: hours are 00-23, minutes and seconds 00-59.");
    }
    seconds_of_day = hour * 3600.0 + minute * 60.0 + second + fraction;
  }
  const std::chrono::year_month_day& ymd = parsed.date;
  const int year = static_cast<int>(ymd.year());
  const unsigned month = static_cast<unsigned>(ymd.month());
  if (year < 1) DateError(text, "has year 0000; years are 0001 to 9999.");
  if (parsed.defect == IsoDateDefect::kMonth) {
    DateError(text, "has month " + std::to_string(month) + "; months are 01 to 12.");
  }
  if (parsed.defect == IsoDateDefect::kDay) {
    DateError(text, "does not exist: " + std::string(kMonthNames[month - 1]) + " " +
                        std::to_string(year) + " has " +
                        std::to_string(DaysInMonth(ymd.year(), ymd.month())) + " days.");
  }
  using std::chrono::sys_days;
  const auto day_of_year =
      static_cast<double>((sys_days{ymd} - sys_days{ymd.year() / 1 / 1}).count());  // 0-based
  const double days_in_year = ymd.year().is_leap() ? 366.0 : 365.0;
  return year + (day_of_year + seconds_of_day / 86400.0) / days_in_year;
}

}  // namespace magcal
