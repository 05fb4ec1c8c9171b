// SqliteStore: installations and acceptance checks (docs/spec/api.md §11;
// storage/migrations/0007_products.sql).

#include <algorithm>
#include <mutex>
#include <string>

#include "magcal/common/digest.h"
#include "magcal/storage/sqlite_store.h"
#include "product_rows.h"
#include "reader_lease.h"
#include "sqlite_checkpointer.h"
#include "sqlite_connection.h"

namespace magcal::storage {
namespace {

constexpr const char* kCalibrationExists = "SELECT 1 FROM calibrations WHERE id = ?1";
constexpr const char* kLastInstallationTime =
    "SELECT created_us FROM installations ORDER BY seq DESC LIMIT 1";
constexpr const char* kMaxInstallationVersion =
    "SELECT max(version) FROM installations WHERE product_serial = ?1";
constexpr const char* kInsertInstallation =
    "INSERT INTO installations (" MAGCAL_INSTALLATION_INSERT_COLUMNS
    ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, "
    "?19, ?20)";
constexpr const char* kSelectInstallationVersion =
    "SELECT " MAGCAL_INSTALLATION_COLUMNS
    " FROM installations WHERE product_serial = ?1 AND version = ?2";
constexpr const char* kSelectCurrentInstallation =
    "SELECT " MAGCAL_INSTALLATION_COLUMNS
    " FROM installations WHERE product_serial = ?1 AND version IS NOT NULL "
    "ORDER BY version DESC LIMIT 1";
constexpr const char* kListInstallations = "SELECT " MAGCAL_INSTALLATION_COLUMNS
                                           " FROM installations WHERE product_serial = ?1 "
                                           "ORDER BY seq DESC LIMIT ?2";
constexpr const char* kSelectInstallationRaw =
    "SELECT " MAGCAL_PRODUCT_RAW_COLUMNS " FROM installations WHERE id = ?1";
constexpr const char* kLastCheckTime =
    "SELECT created_us FROM acceptance_checks ORDER BY seq DESC LIMIT 1";
constexpr const char* kInsertCheck =
    "INSERT INTO acceptance_checks (" MAGCAL_CHECK_INSERT_COLUMNS
    ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)";
constexpr const char* kListChecks = "SELECT " MAGCAL_CHECK_COLUMNS
                                    " FROM acceptance_checks WHERE subject = ?1 AND serial = ?2 "
                                    "ORDER BY seq DESC LIMIT ?3";
constexpr const char* kSelectCheckRaw =
    "SELECT " MAGCAL_PRODUCT_RAW_COLUMNS " FROM acceptance_checks WHERE id = ?1";

/// A time after `last_sql`'s and not before now: strictly increasing in commit order.
std::int64_t NextTime(Connection& w, const char* last_sql) {
  std::int64_t now = store::ToUnixMicros(store::Now());
  Statement st = w.Prepare(last_sql);
  if (st.Step()) now = std::max(now, st.Int(0) + 1);
  return now;
}

/// Binds the raw body at `first` … first + 5.
void BindRaw(Statement& st, int first, const store::RawSamples& s, const EncodedRaw& raw) {
  st.BindText(first, s.content_type)
      .BindText(first + 1, s.content_encoding)
      .BindText(first + 2, CodecOf(raw))
      .Bind(first + 3, static_cast<std::int64_t>(s.bytes.size()))
      .BindText(first + 4, raw.sha256_hex)
      .BindBlob(first + 5,
                raw.deflated ? std::string_view(raw.deflated_bytes) : std::string_view(s.bytes));
}

std::optional<store::RawSamples> LoadRaw(Connection& c, const char* sql, std::string_view id) {
  Statement st = c.Prepare(sql);
  st.BindText(1, id);
  if (!st.Step()) return std::nullopt;
  return rows::ReadProductRaw(StatementRow{st}, st.Blob(5), id);
}

}  // namespace

store::InstallationRecord SqliteStore::AddInstallation(const store::NewInstallation& in,
                                                       const store::InstallationRenderer& render) {
  rows::ValidateInstallation(in);
  const EncodedRaw raw = EncodeRaw(in.samples.bytes, in.samples.content_encoding);
  const std::string host = rows::EncodeTwelve(in.soft_iron, in.hard_iron_nT);
  const std::string effective =
      rows::EncodeTwelve(in.effective.model.matrix, in.effective.model.offset);
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Connection& w = *writer_;
  Transaction tx(w, Transaction::Mode::kImmediate);
  {
    Statement st = w.Prepare(kCalibrationExists);
    st.BindText(1, in.factory_calibration_id);
    if (!st.Step()) throw rows::UnknownFactoryCalibration(in.factory_calibration_id);
  }
  store::Assigned assigned;
  assigned.id = RandomHex(16);
  const std::int64_t now_us = NextTime(w, kLastInstallationTime);
  assigned.created_at = store::FromUnixMicros(now_us);
  if (in.status == store::CalibrationStatus::kAccepted) {
    Statement st = w.Prepare(kMaxInstallationVersion);
    st.BindText(1, in.product_serial);
    st.Step();
    assigned.version = (st.IsNull(0) ? 0 : st.Int(0)) + 1;
  }
  store::RenderedCalibration rendered;
  if (render) rendered = render(in, assigned);
  Statement st = w.Prepare(kInsertInstallation);
  st.BindText(1, assigned.id)
      .BindText(2, in.product_serial)
      .BindOptional(3, assigned.version)
      .Bind(4, now_us)
      .BindText(5, in.sensor_serial)
      .BindText(6, in.factory_calibration_id)
      .Bind(7, in.factory_version)
      .BindText(8, store::WireName(in.status))
      .BindText(9, in.station_id)
      .BindText(10, host)
      .BindText(11, in.effective.unit)
      .BindText(12, effective)
      .BindText(13, rendered.parameter_digest)
      .BindText(14, rendered.document);
  BindRaw(st, 15, in.samples, raw);
  st.Run();
  tx.Commit();
  if (checkpointer_) checkpointer_->Request();
  return rows::StoredInstallation(in, assigned, std::move(rendered));
}

std::optional<store::InstallationRecord> SqliteStore::FindInstallation(
    std::string_view product_serial, std::optional<std::int64_t> version) {
  ReaderLease c(*this);
  Statement st = c->Prepare(version ? kSelectInstallationVersion : kSelectCurrentInstallation);
  st.BindText(1, product_serial);
  if (version) st.Bind(2, *version);
  if (!st.Step()) return std::nullopt;
  return rows::ReadInstallation(StatementRow{st});
}

std::vector<store::InstallationRecord> SqliteStore::ListInstallations(
    std::string_view product_serial, int limit) {
  rows::CheckListing(limit);
  ReaderLease c(*this);
  Statement st = c->Prepare(kListInstallations);
  st.BindText(1, product_serial).Bind(2, std::int64_t{limit});
  std::vector<store::InstallationRecord> out;
  while (st.Step()) out.push_back(rows::ReadInstallation(StatementRow{st}));
  return out;
}

std::optional<store::RawSamples> SqliteStore::FindInstallationSamples(
    std::string_view installation_id) {
  ReaderLease c(*this);
  return LoadRaw(*c, kSelectInstallationRaw, installation_id);
}

store::CheckRecord SqliteStore::AddCheck(const store::NewCheck& check,
                                         const store::CheckRenderer& render) {
  rows::ValidateCheck(check);
  const EncodedRaw raw = EncodeRaw(check.samples.bytes, check.samples.content_encoding);
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Connection& w = *writer_;
  Transaction tx(w, Transaction::Mode::kImmediate);
  store::Assigned assigned;
  assigned.id = RandomHex(16);
  const std::int64_t now_us = NextTime(w, kLastCheckTime);
  assigned.created_at = store::FromUnixMicros(now_us);
  std::string document = render ? render(check, assigned) : std::string();
  Statement st = w.Prepare(kInsertCheck);
  st.BindText(1, assigned.id)
      .BindText(2, store::WireName(check.subject))
      .BindText(3, check.serial)
      .Bind(4, check.set_version)
      .Bind(5, std::int64_t{check.passed ? 1 : 0})
      .Bind(6, now_us)
      .BindText(7, check.station_id)
      .BindText(8, document);
  BindRaw(st, 9, check.samples, raw);
  st.Run();
  tx.Commit();
  if (checkpointer_) checkpointer_->Request();
  return rows::StoredCheck(check, assigned, std::move(document));
}

std::vector<store::CheckRecord> SqliteStore::ListChecks(store::CheckSubject subject,
                                                        std::string_view serial, int limit) {
  rows::CheckListing(limit);
  ReaderLease c(*this);
  Statement st = c->Prepare(kListChecks);
  st.BindText(1, store::WireName(subject)).BindText(2, serial).Bind(3, std::int64_t{limit});
  std::vector<store::CheckRecord> out;
  while (st.Step()) out.push_back(rows::ReadCheck(StatementRow{st}));
  return out;
}

std::optional<store::RawSamples> SqliteStore::FindCheckSamples(std::string_view check_id) {
  ReaderLease c(*this);
  return LoadRaw(*c, kSelectCheckRaw, check_id);
}

}  // namespace magcal::storage
