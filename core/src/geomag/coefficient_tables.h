#pragma once
// Published geomagnetic coefficient tables -> GeographicLib MagneticModel files.
//
// Internal to the build-time converter magcal-geomag-convert (and its tests);
// not part of magcal_core, because magcal_core depends on the files it writes.
//
// Inputs: the IAGA IGRF table (igrf14coeffs.txt, igrf13coeffs.txt: one row per
// g/h, n, m with one column per 5-year epoch and a last secular-variation
// column) and NOAA's WMM .COF file (one row per n, m: g, h, gdot, hdot).
// Outputs (format: https://geographiclib.sourceforge.io/C++/doc/magnetic.html):
//   NAME.wmm      text metadata ("WMMF-2", then "Key  value" lines);
//   NAME.wmm.cof  8-byte ID, then for each epoch and finally the SV set:
//                 int32 N, int32 M (little endian), the C = g coefficients
//                 column-major (m = 0..M outer, n = m..N inner, n = 0
//                 included), then S = h (m = 1..M, n = m..N), as IEEE-754
//                 little-endian doubles, exactly as strtod reads the table.

#include <string>
#include <string_view>
#include <vector>

namespace magcal::geomag {

/// Schmidt semi-normalised coefficients of one epoch (nT) or of the secular
/// variation (nT/yr), degree = order = `degree`.
struct CoefficientSet {
  int degree = 0;
  std::vector<double> g;  ///< g(n, m) at Index(n, m); g(0, 0) = 0
  std::vector<double> h;  ///< h(n, m) at Index(n, m); h(n, 0) = 0

  [[nodiscard]] std::size_t Index(int n, int m) const;
};

/// The metadata lines of NAME.wmm.
struct ModelMetadata {
  std::string name;         ///< e.g. "igrf14"; the files are NAME.wmm and NAME.wmm.cof
  std::string description;  ///< e.g. "International Geomagnetic Reference Field 14th Generation"
  std::string url;
  std::string publisher;
  std::string release_date;  ///< YYYY-MM-DD or empty when the table does not say
  std::string source;        ///< e.g. "igrf14coeffs.txt (SV column 2025-30)"
  std::string id;            ///< exactly 8 characters, e.g. "IGRF14-A", "WMM2025A"
  double radius_m = 6371200.0;
  int num_models = 0;  ///< number of epochs (the SV set is extra)
  double epoch = 0.0;  ///< first epoch, decimal year
  double delta_epoch = 0.0;
  double min_time = 0.0;
  double max_time = 0.0;
  double min_height_m = 0.0;
  double max_height_m = 0.0;
};

/// A whole model: `sets` holds num_models epochs followed by the SV set.
struct ConvertedModel {
  ModelMetadata metadata;
  std::vector<CoefficientSet> sets;
};

/// Parses an IGRF coefficient table. `file_name` (base name) goes into the
/// Source line. Throws magcal::Error(kInvalidArgument) naming the line for a
/// malformed table (wrong column count, unparsable number, duplicate or
/// missing coefficient, irregular epochs).
[[nodiscard]] ConvertedModel ParseIgrfTable(std::string_view text, std::string_view file_name);

/// Parses a WMM .COF file (header "2025.0 WMM-2025 11/13/2024", rows
/// "n m g h gdot hdot", ended by a line of 9s). Same errors as ParseIgrfTable.
[[nodiscard]] ConvertedModel ParseWmmCof(std::string_view text, std::string_view file_name);

/// The text of NAME.wmm; `conversion_date` is written as ConversionDate.
[[nodiscard]] std::string FormatMetadata(const ModelMetadata& metadata,
                                         std::string_view conversion_date);

/// The bytes of NAME.wmm.cof.
[[nodiscard]] std::string EncodeCof(const ConvertedModel& model);

}  // namespace magcal::geomag
