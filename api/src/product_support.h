#pragma once
// What the product routes share (docs/spec/api.md §11): the body of an installation or a
// check, in the formats of a calibration's (JSON or CSV, gzip, the same caps); its site
// field; the JSON of matrices, covariances and gates in the documents they store.

#include <Eigen/Core>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "call.h"
#include "magcal/model/sensor_model.h"
#include "magcal/service/calibration_workflow.h"
#include "magcal/store/store.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/resources.h"

namespace magcal::api::detail {

/// A body of samples as a calibration's, with its raw bytes for the store.
struct SamplesSubmission {
  wire::CalibrationRequest request;
  std::string media;  ///< "application/json" or "text/csv"
  std::string body;   ///< as received (inflated)
  service::ResolvedReference reference;
};

/// Reads and parses the body (415 for another media type), resolves the site field (errors
/// of a CSV body's site named as its query parameters).
SamplesSubmission ReadSamplesSubmission(Call& call);

/// An optional number query parameter (400 naming it for text, 422 when not finite or
/// below `min`).
std::optional<double> NumberParameter(const httplib::Request& req, std::string_view name,
                                      double min, std::string_view unit);
/// An optional integer query parameter ≥ 1.
std::optional<std::int64_t> VersionParameter(const httplib::Request& req, std::string_view name);
/// `?limit=` of a listing (1 … store::kMaxProductListing, default 50).
int LimitParameter(const httplib::Request& req);

/// The stored calibration behind a sensor's parameter set, as `use` ("an installation", "an
/// acceptance check") needs it for the set's uncertainty and noise. A thermal parameter set has
/// none (a model across a range, docs/spec/api.md §10, while both judge one temperature's set):
/// 409 naming the sensor, the version and the way on (`pin_parameter`=N).
wire::CalibrationResource CalibrationBehind(Services& s, const store::ParameterSetVersion& set,
                                            std::string_view use, std::string_view pin_parameter);

using wire::CovarianceJson;
using wire::MatrixJson;
using wire::VectorJson;
nlohmann::json GatesJson(const std::vector<Gate>& gates);
nlohmann::json SiteJson(const Site& site, const ReferenceFieldUsed& field);
/// `overrides` (a JSON body's "gates", a CSV body's gate.<name>=) written into `members`; an
/// unknown name is 422 at /gates/<name> (the parameter gate.<name> for CSV), saying `unknown`
/// and the names there are; then `valid` (the limits' IsValid) is asked.
void ApplyNamedLimits(const std::map<std::string, double>& overrides,
                      const std::map<std::string, double*, std::less<>>& members, bool csv,
                      const std::string& unknown, const std::function<bool(std::string*)>& valid);
/// The inverse of CovarianceJson; nullopt when `doc` is not a 12×12 array of numbers.
std::optional<ParameterCovariance> CovarianceFromJson(const nlohmann::json& doc);

/// The Magcal-Signature value of a served document ("" when the server signs nothing).
std::string SignatureOf(const Services& s, std::string_view document);
/// RFC 9110 §13.1.2 If-None-Match against a strong ETag (weak comparison; "*" matches).
bool NoneMatchHits(std::string_view header, std::string_view etag);

/// The parameter answer of docs/spec/api.md §4.3: ETag, signature, Cache-Control (immutable
/// when `pinned`), 304 when If-None-Match holds the ETag, else 200 with `body`.
void AnswerParameters(Call& call, const std::string& etag, const std::string& signature,
                      bool pinned, const std::string& body);

/// Splices stored documents into {"items":[…]}.
std::string ItemsBody(const std::vector<std::string>& documents);

}  // namespace magcal::api::detail
