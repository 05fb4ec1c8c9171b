#pragma once
// Argument checks and page tokens shared by every store backend, so SQLite and PostgreSQL
// refuse the same input with the same words and issue interchangeable page tokens.
//
// Page tokens (keyset pagination: a page never repeats or skips rows because of writes
// between the requests):
//   "c<seq>"          continues a sensor's calibrations below commit sequence number seq;
//   "p<us>.<serial>"  continues the current-parameter listing after (updated_us, serial);
//   "s<serial>"       continues the sensor listing after serial.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "magcal/common/error.h"
#include "magcal/store/records.h"
#include "magcal/store/store.h"

namespace magcal::storage {

/// Throws kInvalidArgument unless `serial` is [A-Za-z0-9._-]{1,64}.
void ValidateSerial(std::string_view serial);

/// Throws kInvalidArgument naming the field if a number of `c` is not finite.
void ValidateNumbers(const store::NewCalibration& c);

/// Throws kInvalidArgument naming the field if a thermal set's serial, numbers or plateau
/// list (1 … 50 ids) are unusable.
void ValidateThermalSet(const store::NewThermalSet& t);

/// The error AddThermalSet throws when plateau `k` (`id`) is not an accepted calibration of
/// `serial`.
Error NotAPlateau(std::size_t k, const std::string& id, const std::string& serial);

/// The record AddThermalSet returns.
store::ThermalSetRecord StoredThermalSet(const store::NewThermalSet& set,
                                         const store::Assigned& assigned,
                                         store::RenderedThermalSet&& rendered);

/// Returns `page_size` if it is 1 … kMaxPageSize, else throws kInvalidArgument.
int ValidatePageSize(int page_size);

/// The seq below which a calibration listing continues (INT64_MAX for the first page).
std::int64_t DecodeCalibrationToken(const std::string& token);
std::string EncodeCalibrationToken(std::int64_t last_seq);

/// The serial after which a sensor listing continues ("" for the first page).
std::string DecodeSensorsToken(const std::string& token);
std::string EncodeSensorsToken(std::string_view last_serial);

/// The (updated_us, serial) after which a parameter listing continues.
std::pair<std::int64_t, std::string> DecodeParametersToken(const std::string& token);
std::string EncodeParametersToken(std::int64_t last_us, std::string_view last_serial);

/// The error of a database whose schema `version` is newer than the `latest` this binary
/// knows (it refuses to touch it). `database` names it as the message should show it.
store::StorageError NewerSchemaError(const std::string& database, int version, int latest);

/// Store::Health of a store at `expected` schema version whose `schema_version` reads the
/// database's (throwing when it cannot): open, migrated, or why not. Never throws.
store::StoreHealth HealthOf(int expected, const std::function<int()>& schema_version) noexcept;

/// The record AddCalibration returns: what was asked, what the store assigned, what the
/// renderer made of it.
store::CalibrationRecord StoredCalibration(const store::NewCalibration& calibration,
                                           const store::Assigned& assigned,
                                           store::RenderedCalibration&& rendered);

/// The idempotency record stored with `stored` (its answer is the rendered document), if a
/// key was given.
std::optional<store::IdempotencyRecord> StoredIdempotency(
    const std::optional<store::NewIdempotency>& idempotency,
    const store::CalibrationRecord& stored);

}  // namespace magcal::storage
