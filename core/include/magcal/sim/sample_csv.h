#pragma once
// Text forms of a simulation: the docs/spec/api.md sample table as CSV, and a short
// human-readable truth summary. (The JSON form lives with the wire schema.)

#include <iosfwd>

#include "magcal/common/samples.h"
#include "magcal/sim/simulator.h"

namespace magcal::sim {

struct CsvOptions {
  /// Append `kind` and `role` columns (docs/spec/api.md: CSV bodies carry segment kinds
  /// and roles either in `?segments=` or in such columns).
  bool kind_and_role_columns = false;
};

/// Writes the header `segment,yaw_deg,pitch_deg,roll_deg,vx,vy,vz` (plus
/// `,kind,role` when asked) and one row per sample. Numbers are written in the
/// shortest form that reads back to the same double.
void WriteSampleCsv(std::ostream& out, const SampleTable& table, const CsvOptions& options = {});

/// A plain-text summary of the truth: M (V/gauss), c (V), the staged
/// parameters L_eff, a_ij, the true and reference fields, and the row counts.
void WriteTruthSummary(std::ostream& out, const Simulation& simulation);

}  // namespace magcal::sim
