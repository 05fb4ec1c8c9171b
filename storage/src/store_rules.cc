#include "store_rules.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "magcal/common/error.h"

namespace magcal::storage {
namespace {

bool IsSerialChar(char ch) {
  return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
         ch == '.' || ch == '_' || ch == '-';
}

// A store keeps only finite numbers (SQLite would store NaN as NULL, which would surface as
// a confusing NOT NULL failure).
void RequireFinite(double v, const char* what) {
  if (!std::isfinite(v)) {
    throw Error(ErrorKind::kInvalidArgument,
                std::string("the calibration's ") + what +
                    " is not a finite number; the store keeps only finite values");
  }
}

[[noreturn]] void BadToken() {
  throw Error(ErrorKind::kInvalidArgument,
              "the page_token is not one this server issued for this listing; "
              "start again without page_token");
}

// Parses a non-negative decimal without sign or leading junk that fits an int64.
std::optional<std::int64_t> ParseInt(std::string_view s) {
  if (s.empty() || s.size() > 19) return std::nullopt;
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  std::int64_t v = 0;
  for (char ch : s) {
    if (ch < '0' || ch > '9') return std::nullopt;
    if (v > (kMax - (ch - '0')) / 10) return std::nullopt;
    v = v * 10 + (ch - '0');
  }
  return v;
}

}  // namespace

void ValidateSerial(std::string_view serial) {
  const bool ok = !serial.empty() && serial.size() <= 64 &&
                  std::all_of(serial.begin(), serial.end(), IsSerialChar);
  if (!ok) {
    throw Error(ErrorKind::kInvalidArgument,
                "the serial number '" + std::string(serial.substr(0, 80)) +
                    "' is not 1 to 64 characters of A-Z, a-z, 0-9, '.', '_' or '-'");
  }
}

void ValidateNumbers(const store::NewCalibration& c) {
  RequireFinite(c.site.latitude_deg, "site latitude");
  RequireFinite(c.site.longitude_deg, "site longitude");
  RequireFinite(c.site.altitude_m, "site altitude");
  const auto& f = c.reference;
  for (double v :
       {f.north_nT, f.east_nT, f.down_nT, f.total_nT, f.inclination_deg, f.declination_deg}) {
    RequireFinite(v, "reference field");
  }
  if (!c.parameters.model.matrix.allFinite()) RequireFinite(NAN, "parameter matrix");
  if (!c.parameters.model.offset.allFinite()) RequireFinite(NAN, "parameter offset");
}

void ValidateThermalSet(const store::NewThermalSet& t) {
  ValidateSerial(t.serial);
  if (!t.parameters.model.matrix.allFinite()) RequireFinite(NAN, "parameter matrix");
  if (!t.parameters.model.offset.allFinite()) RequireFinite(NAN, "parameter offset");
  if (t.plateau_ids.empty() || t.plateau_ids.size() > 50) {
    throw Error(ErrorKind::kInvalidArgument,
                "a thermal set names 1 to 50 plateau calibrations, not " +
                    std::to_string(t.plateau_ids.size()));
  }
}

Error NotAPlateau(std::size_t k, const std::string& id, const std::string& serial) {
  return Error(ErrorKind::kUnprocessable, "plateau " + std::to_string(k) + " (" + id +
                                              ") is not an accepted calibration of " + serial +
                                              "; nothing was stored");
}

store::ThermalSetRecord StoredThermalSet(const store::NewThermalSet& set,
                                         const store::Assigned& assigned,
                                         store::RenderedThermalSet&& rendered) {
  store::ThermalSetRecord r;
  r.id = assigned.id;
  r.serial = set.serial;
  r.version = assigned.version.value_or(0);
  r.created_at = assigned.created_at;
  r.parameters = set.parameters;
  r.plateau_ids = set.plateau_ids;
  r.parameter_digest = std::move(rendered.parameter_digest);
  r.temperature = std::move(rendered.temperature);
  r.document = std::move(rendered.document);
  r.request = set.request;
  return r;
}

int ValidatePageSize(int page_size) {
  if (page_size < 1 || page_size > store::kMaxPageSize) {
    throw Error(ErrorKind::kInvalidArgument, "page_size must be between 1 and " +
                                                 std::to_string(store::kMaxPageSize) + ", not " +
                                                 std::to_string(page_size));
  }
  return page_size;
}

std::int64_t DecodeCalibrationToken(const std::string& token) {
  if (token.empty()) return std::numeric_limits<std::int64_t>::max();
  if (token[0] != 'c') BadToken();
  const auto seq = ParseInt(std::string_view(token).substr(1));
  if (!seq) BadToken();
  return *seq;
}

std::string EncodeCalibrationToken(std::int64_t last_seq) {
  // Appended, not "c" + ...: GCC 12 at -O3 warns falsely (-Wrestrict, GCC bug 105329) on
  // operator+ of a literal and a temporary string.
  std::string token = "c";
  token += std::to_string(last_seq);
  return token;
}

std::string DecodeSensorsToken(const std::string& token) {
  if (token.empty()) return std::string();
  if (token[0] != 's' || token.size() < 2 || token.size() > 65) BadToken();
  if (!std::all_of(token.begin() + 1, token.end(), IsSerialChar)) BadToken();
  return token.substr(1);
}

std::string EncodeSensorsToken(std::string_view last_serial) {
  std::string token = "s";
  token += last_serial;
  return token;
}

std::pair<std::int64_t, std::string> DecodeParametersToken(const std::string& token) {
  if (token.empty()) return {std::numeric_limits<std::int64_t>::min(), std::string()};
  const auto dot = token.find('.');
  if (token[0] != 'p' || dot == std::string::npos) BadToken();
  const std::string_view digits = std::string_view(token).substr(1, dot - 1);
  const bool negative = !digits.empty() && digits[0] == '-';
  const auto us = ParseInt(negative ? digits.substr(1) : digits);
  if (!us) BadToken();
  return {negative ? -*us : *us, token.substr(dot + 1)};
}

std::string EncodeParametersToken(std::int64_t last_us, std::string_view last_serial) {
  std::string token = "p";
  token += std::to_string(last_us);
  token += '.';
  token += last_serial;
  return token;
}

store::CalibrationRecord StoredCalibration(const store::NewCalibration& calibration,
                                           const store::Assigned& assigned,
                                           store::RenderedCalibration&& rendered) {
  store::CalibrationRecord r;
  r.id = assigned.id;
  r.serial = calibration.serial;
  r.status = calibration.status;
  r.version = assigned.version;
  r.created_at = assigned.created_at;
  r.station_id = calibration.station_id;
  r.method = calibration.method;
  r.site = calibration.site;
  r.reference = calibration.reference;
  r.parameters = calibration.parameters;
  r.quality_passed = calibration.quality_passed;
  r.parameter_digest = std::move(rendered.parameter_digest);
  r.document = std::move(rendered.document);
  return r;
}

std::optional<store::IdempotencyRecord> StoredIdempotency(
    const std::optional<store::NewIdempotency>& idempotency,
    const store::CalibrationRecord& stored) {
  if (!idempotency) return std::nullopt;
  return store::IdempotencyRecord{
      idempotency->scope,         idempotency->key, idempotency->fingerprint, stored.id,
      idempotency->answer_status, stored.document,  stored.created_at};
}

store::StorageError NewerSchemaError(const std::string& database, int version, int latest) {
  return store::StorageError(
      ErrorKind::kUnavailable,
      "the database " + database + " has schema version " + std::to_string(version) +
          ", but this magcal binary knows schema versions up to " + std::to_string(latest) +
          "; run the newer magcal release that wrote it (this binary refuses to touch it)",
      0);
}

store::StoreHealth HealthOf(int expected, const std::function<int()>& schema_version) noexcept {
  store::StoreHealth h;
  h.expected_schema_version = expected;
  try {
    h.schema_version = schema_version();
    h.open = true;
    h.migrated = h.schema_version == h.expected_schema_version;
    if (!h.migrated) {
      h.detail = "the database has schema version " + std::to_string(h.schema_version) +
                 ", expected " + std::to_string(h.expected_schema_version);
    }
  } catch (const std::exception& e) {
    h.open = false;
    try {
      h.detail = e.what();
    } catch (...) {
    }
  } catch (...) {
    h.open = false;
  }
  return h;
}

}  // namespace magcal::storage
