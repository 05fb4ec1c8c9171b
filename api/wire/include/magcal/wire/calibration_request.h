#pragma once
// The body of POST /v1/sensors/{serial}/calibrations (docs/spec/api.md §3 "Submitting a
// calibration"), as JSON or CSV, parsed into one CalibrationRequest.
//
// JSON body: exactly docs/spec/api.md. `reference` defaults to {"model": "igrf14"},
// `turntable.yaw_zero` to "magnetic_north", `method` to "auto", `output_unit`
// to "V", `site.altitude_m` to 0, a segment's `role` to "fit". Optional
// extension: `"gates": {"<gate name>": <limit>, ...}` overrides quality-gate
// limits (positive finite numbers; the names are checked by the estimator).
// `samples.rows` is parsed with nlohmann's SAX interface straight into the
// SampleTable (no DOM of the 2.7 M numbers of a full repetition); a faster scanner
// drives the same handler, and nlohmann's parser reads what it is not sure of.
//
// Columns (JSON `samples.columns`, CSV header row), any order, each at most once:
//   segment            required, integer segment id (>= 0)
//   yaw_deg pitch_deg roll_deg   all three or none; none = attitude-free data
//                      (SampleTable::attitudes_known = false, method must be
//                      "ellipsoid" or "auto")
//   vx vy vz           required, raw output in `output_unit`
//   kind role          CSV only: the segment's kind and role on every row
//                      (role optional, default fit; must agree within a segment)
// Any other column name is a 400.
//
// CSV body (Content-Type: text/csv): a header row then one row per sample,
// comma-separated, "\n" or "\r\n" line ends, no quoting needed (a cell may be
// wrapped in double quotes without embedded commas), blank lines ignored.
// Numbers are parsed with std::from_chars; "nan", "inf" and the like are 422.
// Everything the JSON body carries outside `samples` comes from query parameters:
//   station_id=<text>                 optional
//   latitude_deg=, longitude_deg=     required (degrees, WGS-84)
//   altitude_m=                       optional, default 0
//   date=YYYY-MM-DD | timestamp       required
//   model=igrf14|igrf13|wmm2025       reference model (default igrf14)
//   total_nT=, inclination_deg=, declination_deg=
//                                     measured reference: all three and no model=;
//                                     or model= plus total_nT= alone
//   yaw_zero=magnetic_north|geographic_north   default magnetic_north
//   method=auto|paper|linear|robust|ellipsoid  default auto
//   output_unit=V|counts|nT|uT|mG|gauss        default V
//   segments=<id>:<kind>[:<role>](,<id>:<kind>[:<role>])*
//        e.g. segments=0:roll_sweep:fit,1:yaw_sweep,2:static:validate
//        (role default fit). Either segments= or a kind column, not both.
//   gate.<name>=<limit>               optional quality-gate overrides
// Any other query parameter is ignored (the HTTP layer owns its own ones).
//
// Error pointers for CSV cells use the JSON-equivalent "/samples/rows/<data row>/<column>";
// the message also names the line of the CSV text.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "magcal/common/samples.h"
#include "magcal/estimate/calibration_options.h"
#include "magcal/geomag/site_inputs.h"
#include "magcal/model/site.h"

namespace magcal::wire {

/// Where the sensor stood (docs/spec/api.md `site`) and the turntable's yaw origin
/// (`turntable.yaw_zero`): the core types (magcal/model/site.h), the same on the wire.
using magcal::Site;
using magcal::YawZero;

/// The reference field (docs/spec/api.md `reference`). Exactly one of:
///  - model only: field from the model at the site;
///  - model + total_nT: direction from the model, magnitude measured;
///  - no model, total_nT + inclination_deg + declination_deg: measured field.
struct ReferenceSpec {
  std::optional<std::string> model;       ///< "igrf14" | "igrf13" | "wmm2025"
  std::optional<double> total_nT;         ///< measured total intensity F, nT
  std::optional<double> inclination_deg;  ///< measured I, degrees, positive down
  std::optional<double> declination_deg;  ///< measured D, degrees, positive east

  [[nodiscard]] bool measured() const { return !model.has_value(); }
  friend bool operator==(const ReferenceSpec&, const ReferenceSpec&) = default;
};

/// The accepted value sets (docs/spec/api.md).
bool IsKnownMethod(std::string_view method);  ///< auto paper linear robust ellipsoid
/// The output units a request may name: the one list, which validation, its sentence and
/// the CLI's check read.
inline constexpr std::array<std::string_view, 6> kOutputUnits = {"V",  "counts", "nT",
                                                                 "uT", "mG",     "gauss"};

bool IsKnownOutputUnit(std::string_view unit);   ///< V counts nT uT mG gauss
bool IsKnownFieldModel(std::string_view model);  ///< igrf14 igrf13 wmm2025

/// One parsed and validated calibration submission.
struct CalibrationRequest {
  std::string station_id;  ///< empty when not given
  Site site;
  ReferenceSpec reference{std::string(GeomagModelName(kDefaultGeomagModel)), {}, {}, {}};
  YawZero yaw_zero = YawZero::kMagneticNorth;
  /// `turntable.angle_sigma_deg` (extension; CSV: ?angle_sigma_deg=): the turntable's
  /// per-setting angle error, 1 σ, degrees, 0 to 5; absent: estimated from the data.
  std::optional<double> angle_sigma_deg;
  /// `sensor_axes` (extension; CSV: ?sensor_axes=): "right_handed" (default) or
  /// "left_handed"; the handedness gate holds det(M) to it.
  bool right_handed_axes = true;
  Method method = Method::kAuto;                 ///< as sent (kAuto is resolved by the estimator)
  std::string output_unit = "V";                 ///< unit of vx, vy, vz
  std::map<std::string, double> gate_overrides;  ///< gate name -> limit (extension)
  magcal::SampleTable table;                     ///< segments and rows; attitudes_known
};

/// Minimum number of sample rows accepted before the estimators see a request
/// (the 9 of a general ellipsoid plus one); the physics checks stay in core.
inline constexpr std::size_t kMinSampleRows = 10;

// Caps checked while parsing, before anything is allocated for the values beyond them, so
// that no body shape costs more memory than a few times its size (JSON and CSV alike).
/// Sample rows per request (a full 1-degree turntable repetition is ~400 000, a run of two
/// at half a degree ~1 600 000; 2 000 000 rows are a 112 MB table), and at most
/// one per `min_row_bytes` of body: a usable row holds 4 numbers at least ("0,1,1,1\n" is
/// 8 bytes of CSV, "[0,1,1,1]," 10 of JSON), so a body of empty or short rows cannot make
/// 56-byte samples by the million (MaxRowsFor).
inline constexpr std::size_t kMaxSampleRows = 2'000'000;
[[nodiscard]] constexpr std::size_t MaxRowsFor(std::size_t body_bytes, std::size_t min_row_bytes) {
  const std::size_t n = body_bytes / min_row_bytes + 16;
  return n < kMaxSampleRows ? n : kMaxSampleRows;
}
/// Sample columns.
inline constexpr std::size_t kMaxColumns = 32;
/// Bytes of one CSV line.
inline constexpr std::size_t kMaxCsvLineBytes = 4096;
/// JSON: nesting depth, values outside samples.rows (at most 1000 + one per 18 body
/// bytes), bytes of a string or member name outside samples.rows, and cells buffered when
/// rows come before columns (at most one per 4 body bytes: a buffered cell takes 16 bytes,
/// so the buffer stays within 4× the body and a worst-case body within 8× in all; a real
/// row's numbers take 5 bytes or more each, "2.5313," 7).
inline constexpr std::size_t kMaxJsonDepth = 32;
inline constexpr std::size_t kMaxJsonValues = 100'000;
inline constexpr std::size_t kMaxJsonStringBytes = 4096;
inline constexpr std::size_t kMaxBufferedCells = 4'000'000;

/// Parses and validates a JSON body. Throws ValidationError listing every
/// problem found (400 malformed / 422 unusable, see validation.h).
CalibrationRequest ParseCalibrationJson(std::string_view body);

/// Query parameters of a CSV submission, name -> value (already URL-decoded).
using QueryParams = std::multimap<std::string, std::string, std::less<>>;

/// Parses and validates a CSV body with its query parameters (see above).
CalibrationRequest ParseCalibrationCsv(std::string_view body, const QueryParams& query);

/// Parses a `?segments=` value into segments (throws ValidationError, parameter "segments").
std::vector<magcal::Segment> ParseSegmentsQuery(std::string_view value);
/// The `?segments=` value of a segment list (inverse of ParseSegmentsQuery).
std::string FormatSegmentsQuery(const std::vector<magcal::Segment>& segments);

/// The request as an docs/spec/api.md JSON body (doubles printed so they round-trip exactly).
std::string RenderCalibrationJson(const CalibrationRequest& request);
/// The sample table as CSV with kind and role columns, so it stands alone:
/// header "segment,kind,role[,yaw_deg,pitch_deg,roll_deg],vx,vy,vz".
std::string RenderSamplesCsv(const magcal::SampleTable& table);

/// Only the samples as JSON: {"segments":[...],"samples":{"columns":[...],"rows":[...]}}
/// ("segments" left out when `with_segments` is false: a CSV body whose kinds came
/// from a ?segments= query the store did not keep).
std::string RenderSamplesJson(const magcal::SampleTable& table, bool with_segments = true);

/// Content negotiation of GET /v1/calibrations/{id}/samples. `stored_body` is the
/// stored body after gzip decoding (it passed validation when it was stored). It is
/// returned unchanged when already in the wanted format; otherwise converted:
/// JSON -> CSV gives RenderSamplesCsv (with kind and role columns); CSV -> JSON gives
/// RenderSamplesJson (segments only when the CSV had a kind column). Throws
/// ValidationError if the stored body does not parse.
enum class SamplesFormat { kJson, kCsv };
std::string ConvertSamples(std::string_view stored_body, SamplesFormat stored_format,
                           SamplesFormat wanted);

}  // namespace magcal::wire
