#pragma once
// Renderings of a parameter set for production lines: the service's JSON, one
// CSV row, or a C header to compile into firmware. Numbers are printed in the
// shortest form that reads back to the same double, so nothing is lost.

#include <string>

#include "magcal/wire/resources.h"

namespace magcal::cli {

/// The CSV header matching ParametersCsvRow.
std::string ParametersCsvHeader();
/// serial,version,calibration_id,created_at,unit,m11..m33,c1..c3,k11..k33,digest
/// (m = matrix, c = offset, k = compensation_matrix, row-major).
std::string ParametersCsvRow(const wire::ParameterSet& set);
/// A self-contained C header with the matrix, offset and compensation matrix; for a thermal
/// set also its temperature block (MAGCAL_THERMAL, MAGCAL_T0_C, the range, the coefficients).
/// A set without the block renders exactly as before thermal sets existed.
std::string ParametersCHeader(const wire::ParameterSet& set);
/// BadInput for a thermal set: its block does not fit a CSV row (`magcal params --format csv`).
void RefuseThermalInCsv(const wire::ParameterSet& set);

}  // namespace magcal::cli
