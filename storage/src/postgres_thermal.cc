// PostgresStore: thermal parameter sets (docs/spec/api.md §10), the queries of
// sqlite_thermal.cc in PostgreSQL's dialect.

#include "magcal/common/digest.h"
#include "postgres_store_internal.h"
#include "store_rows.h"
#include "store_rules.h"

namespace magcal::storage {
namespace {

using pg::Connection;
using pg::Params;
using pg::Result;

constexpr const char* kPlateauSeq =
    "SELECT seq FROM calibrations WHERE id = $1 AND serial = $2 AND status = 'accepted'";
constexpr const char* kInsertThermal =
    "INSERT INTO thermal_sets (id, serial, version, created_us, parameter_digest, temperature, "
    "document, request, unit, m11, m12, m13, m21, m22, m23, m31, m32, m33, c1, c2, c3) VALUES "
    "($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, "
    "$20, $21) RETURNING seq";
constexpr const char* kInsertPlateau =
    "INSERT INTO thermal_set_plateaus (thermal_seq, position, calibration_seq) "
    "VALUES ($1, $2, $3)";
constexpr const char* kSetCurrentVersion =
    "UPDATE sensors SET current_version = $2, updated_us = $3 WHERE serial = $1";
constexpr const char* kSelectThermal =
    "SELECT " MAGCAL_THERMAL_SET_COLUMNS " FROM thermal_sets c WHERE c.id = $1";
constexpr const char* kSelectPlateaus = MAGCAL_THERMAL_PLATEAUS_SELECT "$1 ORDER BY p.position";

std::vector<std::int64_t> PlateauSeqs(Connection& w, const store::NewThermalSet& set) {
  std::vector<std::int64_t> seqs;
  for (std::size_t k = 0; k < set.plateau_ids.size(); ++k) {
    const Result r = w.Exec(kPlateauSeq, Params().Text(set.plateau_ids[k]).Text(set.serial),
                            "reading a plateau calibration");
    if (r.Rows() == 0) throw NotAPlateau(k, set.plateau_ids[k], set.serial);
    seqs.push_back(r.Int(0, 0));
  }
  return seqs;
}

std::int64_t InsertThermal(Connection& w, const store::NewThermalSet& t, const store::Assigned& a,
                           const store::RenderedThermalSet& r) {
  Params p;
  p.Text(a.id).Text(t.serial).Int(*a.version).Int(store::ToUnixMicros(a.created_at));
  p.Text(r.parameter_digest).Text(r.temperature).Text(r.document).Text(t.request);
  p.Text(t.parameters.unit);
  rows::ForEachParameter(t.parameters.model, [&p](double v) { p.Real(v); });
  return w.Exec(kInsertThermal, p, "storing a thermal set").Int(0, 0);
}

}  // namespace

store::ThermalSetRecord PostgresStore::AddThermalSet(const store::NewThermalSet& set,
                                                     const store::ThermalSetRenderer& render) {
  ValidateThermalSet(set);
  return Write<store::ThermalSetRecord>([&](Connection& w) {
    const std::vector<std::int64_t> plateaus = PlateauSeqs(w, set);
    const store::Assigned assigned = AssignNext(w, set.serial, true);
    store::RenderedThermalSet rendered;
    if (render) rendered = render(set, assigned);
    const std::int64_t seq = InsertThermal(w, set, assigned, rendered);
    for (std::size_t k = 0; k < plateaus.size(); ++k) {
      w.Exec(kInsertPlateau, Params().Int(seq).Int(static_cast<std::int64_t>(k)).Int(plateaus[k]),
             "storing a thermal set's plateau");
    }
    w.Exec(kSetCurrentVersion,
           Params()
               .Text(set.serial)
               .Int(*assigned.version)
               .Int(store::ToUnixMicros(assigned.created_at)),
           "updating the sensor's current parameter set");
    return StoredThermalSet(set, assigned, std::move(rendered));
  });
}

std::optional<store::ThermalSetRecord> PostgresStore::FindThermalSet(std::string_view id) {
  return Read<std::optional<store::ThermalSetRecord>>(
      [&](Connection& c) -> std::optional<store::ThermalSetRecord> {
        const Result r = c.Exec(kSelectThermal, Params().Text(id), "reading a thermal set");
        if (r.Rows() == 0) return std::nullopt;
        store::ThermalSetRecord t = rows::ReadThermalSet(pg::RowView{r, 0});
        const Result p = c.Exec(kSelectPlateaus, Params().Int(r.Int(0, rows::kThermalSeqColumn)),
                                "reading a thermal set's plateaus");
        for (int k = 0; k < p.Rows(); ++k) t.plateau_ids.push_back(p.Text(k, 0));
        return t;
      });
}

}  // namespace magcal::storage
