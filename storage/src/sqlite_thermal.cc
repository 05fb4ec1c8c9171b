// SqliteStore: thermal parameter sets (docs/spec/api.md §10). A thermal set takes the next
// version of its serial's one sequence and becomes its current set, in one transaction.

#include "magcal/common/digest.h"
#include "magcal/storage/sqlite_store.h"
#include "reader_lease.h"
#include "sqlite_checkpointer.h"
#include "sqlite_connection.h"
#include "store_rows.h"
#include "store_rules.h"

namespace magcal::storage {
namespace {

constexpr const char* kPlateauSeq =
    "SELECT seq FROM calibrations WHERE id = ?1 AND serial = ?2 AND status = 'accepted'";
constexpr const char* kInsertThermal =
    "INSERT INTO thermal_sets (id, serial, version, created_us, parameter_digest, temperature, "
    "document, request, unit, m11, m12, m13, m21, m22, m23, m31, m32, m33, c1, c2, c3) VALUES "
    "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, "
    "?20, ?21)";
constexpr const char* kInsertPlateau =
    "INSERT INTO thermal_set_plateaus (thermal_seq, position, calibration_seq) "
    "VALUES (?1, ?2, ?3)";
constexpr const char* kSetCurrentVersion =
    "UPDATE sensors SET current_version = ?2, updated_us = ?3 WHERE serial = ?1";
constexpr const char* kSelectThermal =
    "SELECT " MAGCAL_THERMAL_SET_COLUMNS " FROM thermal_sets c WHERE c.id = ?1";
constexpr const char* kSelectPlateaus = MAGCAL_THERMAL_PLATEAUS_SELECT "?1 ORDER BY p.position";

/// The seq of every plateau, each an accepted calibration of the serial (else it throws).
std::vector<std::int64_t> PlateauSeqs(Connection& w, const store::NewThermalSet& set) {
  std::vector<std::int64_t> seqs;
  for (std::size_t k = 0; k < set.plateau_ids.size(); ++k) {
    Statement st = w.Prepare(kPlateauSeq);
    st.BindText(1, set.plateau_ids[k]).BindText(2, set.serial);
    if (!st.Step()) throw NotAPlateau(k, set.plateau_ids[k], set.serial);
    seqs.push_back(st.Int(0));
  }
  return seqs;
}

std::int64_t InsertThermalRow(Connection& w, const store::NewThermalSet& t,
                              const store::Assigned& a, const store::RenderedThermalSet& r) {
  Statement st = w.Prepare(kInsertThermal);
  st.BindText(1, a.id)
      .BindText(2, t.serial)
      .Bind(3, *a.version)
      .Bind(4, store::ToUnixMicros(a.created_at))
      .BindText(5, r.parameter_digest)
      .BindText(6, r.temperature)
      .BindText(7, r.document)
      .BindText(8, t.request)
      .BindText(9, t.parameters.unit);
  int column = 10;
  rows::ForEachParameter(t.parameters.model, [&](double v) { st.Bind(column++, v); });
  st.Run();
  return sqlite3_last_insert_rowid(w.handle());
}

}  // namespace

store::ThermalSetRecord SqliteStore::AddThermalSet(const store::NewThermalSet& set,
                                                   const store::ThermalSetRenderer& render) {
  ValidateThermalSet(set);
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Connection& w = *writer_;
  Transaction tx(w, Transaction::Mode::kImmediate);
  const std::vector<std::int64_t> plateaus = PlateauSeqs(w, set);
  const store::Assigned assigned = AssignNext(w, set.serial, true);
  const std::int64_t now_us = store::ToUnixMicros(assigned.created_at);
  store::RenderedThermalSet rendered;
  if (render) rendered = render(set, assigned);
  const std::int64_t seq = InsertThermalRow(w, set, assigned, rendered);
  for (std::size_t k = 0; k < plateaus.size(); ++k) {
    w.Prepare(kInsertPlateau)
        .Bind(1, seq)
        .Bind(2, static_cast<std::int64_t>(k))
        .Bind(3, plateaus[k])
        .Run();
  }
  w.Prepare(kSetCurrentVersion)
      .BindText(1, set.serial)
      .Bind(2, *assigned.version)
      .Bind(3, now_us)
      .Run();
  tx.Commit();
  if (checkpointer_) checkpointer_->Request();
  return StoredThermalSet(set, assigned, std::move(rendered));
}

std::optional<store::ThermalSetRecord> SqliteStore::FindThermalSet(std::string_view id) {
  ReaderLease c(*this);
  Statement st = c->Prepare(kSelectThermal);
  st.BindText(1, id);
  if (!st.Step()) return std::nullopt;
  store::ThermalSetRecord t = rows::ReadThermalSet(StatementRow{st});
  Statement p = c->Prepare(kSelectPlateaus);
  p.Bind(1, st.Int(rows::kThermalSeqColumn));
  while (p.Step()) t.plateau_ids.push_back(p.Text(0));
  return t;
}

}  // namespace magcal::storage
