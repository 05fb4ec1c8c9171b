// PostgresStore: installations and acceptance checks, as the SQLite store keeps them
// (postgresql/0006_products.sql).

#include <algorithm>
#include <string>

#include "magcal/common/digest.h"
#include "postgres_store_internal.h"
#include "product_rows.h"

namespace magcal::storage {
namespace {

using pg::Connection;
using pg::Params;
using pg::Result;

constexpr const char* kPgCalibrationExists = "SELECT 1 FROM calibrations WHERE id = $1";
constexpr const char* kPgLastInstallationTime =
    "SELECT created_us FROM installations ORDER BY seq DESC LIMIT 1";
constexpr const char* kPgMaxInstallationVersion =
    "SELECT max(version) FROM installations WHERE product_serial = $1";
constexpr const char* kPgInsertInstallation =
    "INSERT INTO installations (" MAGCAL_INSTALLATION_INSERT_COLUMNS
    ") VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, "
    "$19, $20)";
constexpr const char* kPgSelectInstallationVersion =
    "SELECT " MAGCAL_INSTALLATION_COLUMNS
    " FROM installations WHERE product_serial = $1 AND version = $2";
constexpr const char* kPgSelectCurrentInstallation =
    "SELECT " MAGCAL_INSTALLATION_COLUMNS
    " FROM installations WHERE product_serial = $1 AND version IS NOT NULL "
    "ORDER BY version DESC LIMIT 1";
constexpr const char* kPgListInstallations = "SELECT " MAGCAL_INSTALLATION_COLUMNS
                                             " FROM installations WHERE product_serial = $1 "
                                             "ORDER BY seq DESC LIMIT $2";
constexpr const char* kPgSelectInstallationRaw =
    "SELECT " MAGCAL_PRODUCT_RAW_COLUMNS " FROM installations WHERE id = $1";
constexpr const char* kPgLastCheckTime =
    "SELECT created_us FROM acceptance_checks ORDER BY seq DESC LIMIT 1";
constexpr const char* kPgInsertCheck =
    "INSERT INTO acceptance_checks (" MAGCAL_CHECK_INSERT_COLUMNS
    ") VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14)";
constexpr const char* kPgListChecks = "SELECT " MAGCAL_CHECK_COLUMNS
                                      " FROM acceptance_checks WHERE subject = $1 AND serial = $2 "
                                      "ORDER BY seq DESC LIMIT $3";
constexpr const char* kPgSelectCheckRaw =
    "SELECT " MAGCAL_PRODUCT_RAW_COLUMNS " FROM acceptance_checks WHERE id = $1";

std::int64_t PgNextTime(Connection& w, const char* last_sql) {
  std::int64_t now = store::ToUnixMicros(store::Now());
  const Result r = w.Exec(last_sql, {}, "reading the last product write time");
  if (r.Rows() > 0) now = std::max(now, r.Int(0, 0) + 1);
  return now;
}

void AddRaw(Params& p, const store::RawSamples& s, const EncodedRaw& raw) {
  p.Text(s.content_type)
      .Text(s.content_encoding)
      .Text(CodecOf(raw))
      .Int(static_cast<std::int64_t>(s.bytes.size()))
      .Text(raw.sha256_hex)
      .Bytes(raw.deflated ? std::string_view(raw.deflated_bytes) : std::string_view(s.bytes));
}

std::optional<store::RawSamples> PgLoadRaw(Connection& c, const char* sql, std::string_view id) {
  const Result r = c.Exec(sql, Params().Text(id), "reading a product row's raw body");
  if (r.Rows() == 0) return std::nullopt;
  return rows::ReadProductRaw(pg::RowView{r, 0}, r.Bytes(0, 5), id);
}

}  // namespace

store::InstallationRecord PostgresStore::AddInstallation(
    const store::NewInstallation& in, const store::InstallationRenderer& render) {
  rows::ValidateInstallation(in);
  const EncodedRaw raw = EncodeRaw(in.samples.bytes, in.samples.content_encoding);
  const std::string host = rows::EncodeTwelve(in.soft_iron, in.hard_iron_nT);
  const std::string effective =
      rows::EncodeTwelve(in.effective.model.matrix, in.effective.model.offset);
  return Write<store::InstallationRecord>([&](Connection& w) {
    if (w.Exec(kPgCalibrationExists, Params().Text(in.factory_calibration_id),
               "looking the factory calibration up")
            .Rows() == 0) {
      throw rows::UnknownFactoryCalibration(in.factory_calibration_id);
    }
    store::Assigned assigned;
    assigned.id = RandomHex(16);
    const std::int64_t now_us = PgNextTime(w, kPgLastInstallationTime);
    assigned.created_at = store::FromUnixMicros(now_us);
    if (in.status == store::CalibrationStatus::kAccepted) {
      const Result r = w.Exec(kPgMaxInstallationVersion, Params().Text(in.product_serial),
                              "reading a product's last version");
      assigned.version = r.OptionalInt(0, 0).value_or(0) + 1;
    }
    store::RenderedCalibration rendered;
    if (render) rendered = render(in, assigned);
    Params p;
    p.Text(assigned.id)
        .Text(in.product_serial)
        .OptionalInt(assigned.version)
        .Int(now_us)
        .Text(in.sensor_serial)
        .Text(in.factory_calibration_id)
        .Int(in.factory_version)
        .Text(store::WireName(in.status))
        .Text(in.station_id)
        .Text(host)
        .Text(in.effective.unit)
        .Text(effective)
        .Text(rendered.parameter_digest)
        .Text(rendered.document);
    AddRaw(p, in.samples, raw);
    w.Exec(kPgInsertInstallation, p, "storing an installation");
    return rows::StoredInstallation(in, assigned, std::move(rendered));
  });
}

std::optional<store::InstallationRecord> PostgresStore::FindInstallation(
    std::string_view product_serial, std::optional<std::int64_t> version) {
  return Read<std::optional<store::InstallationRecord>>(
      [&](Connection& c) -> std::optional<store::InstallationRecord> {
        Params p;
        p.Text(product_serial);
        if (version) p.Int(*version);
        const Result r =
            c.Exec(version ? kPgSelectInstallationVersion : kPgSelectCurrentInstallation, p,
                   "reading an installation");
        if (r.Rows() == 0) return std::nullopt;
        return rows::ReadInstallation(pg::RowView{r, 0});
      });
}

std::vector<store::InstallationRecord> PostgresStore::ListInstallations(
    std::string_view product_serial, int limit) {
  rows::CheckListing(limit);
  return Read<std::vector<store::InstallationRecord>>([&](Connection& c) {
    const Result r = c.Exec(kPgListInstallations, Params().Text(product_serial).Int(limit),
                            "listing installations");
    std::vector<store::InstallationRecord> out;
    for (int i = 0; i < r.Rows(); ++i) out.push_back(rows::ReadInstallation(pg::RowView{r, i}));
    return out;
  });
}

std::optional<store::RawSamples> PostgresStore::FindInstallationSamples(
    std::string_view installation_id) {
  return Read<std::optional<store::RawSamples>>(
      [&](Connection& c) { return PgLoadRaw(c, kPgSelectInstallationRaw, installation_id); });
}

store::CheckRecord PostgresStore::AddCheck(const store::NewCheck& check,
                                           const store::CheckRenderer& render) {
  rows::ValidateCheck(check);
  const EncodedRaw raw = EncodeRaw(check.samples.bytes, check.samples.content_encoding);
  return Write<store::CheckRecord>([&](Connection& w) {
    store::Assigned assigned;
    assigned.id = RandomHex(16);
    const std::int64_t now_us = PgNextTime(w, kPgLastCheckTime);
    assigned.created_at = store::FromUnixMicros(now_us);
    std::string document = render ? render(check, assigned) : std::string();
    Params p;
    p.Text(assigned.id)
        .Text(store::WireName(check.subject))
        .Text(check.serial)
        .Int(check.set_version)
        .Bool(check.passed)
        .Int(now_us)
        .Text(check.station_id)
        .Text(document);
    AddRaw(p, check.samples, raw);
    w.Exec(kPgInsertCheck, p, "storing an acceptance check");
    return rows::StoredCheck(check, assigned, std::move(document));
  });
}

std::vector<store::CheckRecord> PostgresStore::ListChecks(store::CheckSubject subject,
                                                          std::string_view serial, int limit) {
  rows::CheckListing(limit);
  return Read<std::vector<store::CheckRecord>>([&](Connection& c) {
    const Result r =
        c.Exec(kPgListChecks, Params().Text(store::WireName(subject)).Text(serial).Int(limit),
               "listing acceptance checks");
    std::vector<store::CheckRecord> out;
    for (int i = 0; i < r.Rows(); ++i) out.push_back(rows::ReadCheck(pg::RowView{r, i}));
    return out;
  });
}

std::optional<store::RawSamples> PostgresStore::FindCheckSamples(std::string_view check_id) {
  return Read<std::optional<store::RawSamples>>(
      [&](Connection& c) { return PgLoadRaw(c, kPgSelectCheckRaw, check_id); });
}

}  // namespace magcal::storage
