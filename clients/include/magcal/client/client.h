#pragma once
// magcal client library: what calibration stations and production stations
// need from the service (docs/spec/api.md), in one class.
//
//   magcal::client::ClientOptions options;
//   options.server_url = "http://calib.example:8080";
//   options.api_key = std::getenv("MAGCAL_KEY");
//   options.cache_dir = magcal::client::DefaultCacheDirectory();
//   magcal::client::Client client(options);
//
//   // calibration station: submit a run, read the verdict
//   auto result = client.Submit("SN-0042", magcal::client::Submission::Json(body));
//   if (!result.accepted) { ... result.calibration.quality.reasons ... }
//
//   // production station: the current parameter set, verified, cached
//   auto params = client.Parameters("SN-0042");
//   magcal::client::Compensator compensator(params.set);
//   Eigen::Vector3d b_nT = compensator.FieldBody_nT(v);
//
// Every request carries X-Request-Id and, when a key is set, the bearer key.
// Failures throw ClientError (errors.h) with a kind that maps to an exit code.
// A Client is cheap to copy and keeps no connection open between calls; one
// instance may be used from several threads at once (each call opens its own
// connection; the cache replaces files atomically).

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magcal/client/cache.h"
#include "magcal/client/compensator.h"
#include "magcal/client/errors.h"
#include "magcal/client/options.h"
#include "magcal/client/trust.h"
#include "magcal/wire/calibration_request.h"
#include "magcal/wire/resources.h"

namespace magcal::client {

namespace detail {
class HttpTransport;
}

/// Called while a body is uploaded: bytes sent so far, total bytes.
using UploadProgress = std::function<void(std::size_t sent, std::size_t total)>;

/// Where and when to ask for the site field (GET /v1/field).
struct FieldRequest {
  double latitude_deg = 0.0;   ///< geodetic, degrees
  double longitude_deg = 0.0;  ///< degrees east
  double altitude_m = 0.0;     ///< above the WGS-84 ellipsoid, metres
  std::string date;            ///< "2020-01-01" or a UTC timestamp
  std::string model{GeomagModelName(kDefaultGeomagModel)};
};

/// A calibration run to submit (POST /v1/sensors/{serial}/calibrations).
struct Submission {
  enum class Format { kJson, kCsv };
  Format format = Format::kJson;
  std::string body;  ///< the uncompressed body: docs/spec/api.md JSON, or CSV with a header row
  /// CSV only: what the JSON body would carry outside `samples` (site, reference,
  /// method, segments, ...), as query parameters (see magcal/wire/calibration_request.h).
  wire::QueryParams query;
  /// Sent as Idempotency-Key, identical on every retry. Empty: the client makes
  /// a random one (SubmitResult::idempotency_key tells which).
  std::string idempotency_key;
  bool gzip = true;         ///< send Content-Encoding: gzip (recommended: ~3x smaller)
  UploadProgress progress;  ///< optional

  static Submission Json(std::string body) {
    Submission s;
    s.body = std::move(body);
    return s;
  }
  static Submission Csv(std::string body, wire::QueryParams query) {
    Submission s;
    s.format = Format::kCsv;
    s.body = std::move(body);
    s.query = std::move(query);
    return s;
  }
};

/// The service's answer to a submission.
struct SubmitResult {
  wire::CalibrationResource calibration;  ///< the verdict, parameters and figures
  std::string body;                       ///< the answer as received (JSON)
  int http_status = 0;                    ///< 201 (created), or 200 when the key was replayed
  bool accepted = false;                  ///< calibration.status == "accepted"
  std::string location;                   ///< Location header (/v1/calibrations/{id})
  std::string idempotency_key;            ///< the key sent
  int attempts = 0;                       ///< how many times the body was sent
};

/// Where a parameter answer came from.
enum class ParameterSource {
  kServer,       ///< a fresh 200 from the server
  kRevalidated,  ///< the server said 304: the cached copy is current
  kCache,        ///< the server was unreachable: the cached copy, possibly stale
};

/// A verified parameter set (its digest matches its content, and its signature verified
/// when the station has a trust file).
struct ParametersResult {
  wire::ParameterSet set;
  std::string body;  ///< the answer text as the server sent it: the signed document
  std::string etag;
  std::string signature;  ///< its Magcal-Signature value; empty when it came unsigned
  std::string signed_by;  ///< the key id it verified against the trust file; empty: unchecked
  ParameterSource source = ParameterSource::kServer;
  /// When the server last confirmed this answer (UTC); for kCache the age of the copy.
  std::string fetched_at;
  /// kCache only: why the server was not used (the transport failure).
  std::string offline_reason;
  /// A product's effective set (docs/spec/api.md §11.3) whose sensor's factory set has moved
  /// on since it was built: the sensor's newer factory version (header Magcal-Factory-Moved-On,
  /// on a 304 too; offline, the cached answer's lineage). The set itself is unchanged.
  std::optional<long long> factory_moved_on;
};

/// Whose set: a sensor's, or a product's effective set (a product serial is its own namespace).
enum class SetOwner { kSensor, kProduct };

/// The answer of an acceptance check (docs/spec/api.md §11.4), stored "as found".
struct CheckResult {
  bool passed = false;
  std::vector<std::string> reasons;  ///< one sentence per failed figure
  std::string body;                  ///< the stored check as received (JSON)
};

/// One set of a bulk page with the document its signature covers (docs/spec/api.md §6.4).
struct SignedParameterSet {
  wire::ParameterSet set;
  std::string document;   ///< the signed bytes (the set's own GET body)
  std::string signature;  ///< the item's "signature"; empty when it came unsigned
  std::string signed_by;  ///< the key id it verified against the trust file; empty: unchecked
};
struct SignedParameterPage {
  std::vector<SignedParameterSet> items;
  std::optional<std::string> next_page_token;
};

class Client {
 public:
  /// Throws ClientError(kBadInput) when options.IsValid() fails.
  explicit Client(ClientOptions options);
  ~Client();
  Client(const Client&);
  Client& operator=(const Client&);
  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;

  /// The site field, GET /v1/field.
  [[nodiscard]] wire::FieldAnswer Field(const FieldRequest& request) const;

  /// Submits a calibration run, gzip-compressed unless turned off, with an
  /// Idempotency-Key so that a retry after a timeout returns the first answer
  /// instead of making a second record. A rejected calibration is a result
  /// (accepted == false), not an exception. Throws ClientError for 4xx/5xx and
  /// transport failures.
  [[nodiscard]] SubmitResult Submit(const std::string& serial, const Submission& submission) const;

  /// The current (no version) or a pinned parameter set of `serial`. With a
  /// cache directory the request carries If-None-Match, a 304 answers from the
  /// cache, every 200 refreshes it, and when the server is unreachable (or
  /// answers 502/503/504) the cached copy is returned with source == kCache.
  /// Every answer, fresh or cached, is digest-verified; a mismatch throws
  /// ClientError(kServerError). Its signature is checked with the options' trust file
  /// (TrustPolicy): a refused set throws ClientError(kUntrusted). A cached entry that fails
  /// either is not used: the server is asked afresh, and when it is unreachable the
  /// refusal is thrown, naming the cache file.
  [[nodiscard]] ParametersResult Parameters(const std::string& serial,
                                            std::optional<long long> version = {}) const;
  /// The same for a sensor's set or a product's effective set (GET
  /// /v1/products/{serial}/parameters), cached apart from the sensors' and verified the same way.
  [[nodiscard]] ParametersResult Parameters(const std::string& serial,
                                            std::optional<long long> version, SetOwner owner) const;

  /// Runs an acceptance check of a sensor's or a product's set (POST …/checks): `submission`
  /// is the poses' body (JSON or CSV with its query), `query` what the check adds (version,
  /// fixture_*_std_*). A failed check is a result (passed == false), not an exception.
  [[nodiscard]] CheckResult SubmitCheck(SetOwner owner, const std::string& serial,
                                        const Submission& submission,
                                        const wire::QueryParams& query) const;

  /// One page of GET /v1/parameters?updated_since=T: the current parameter
  /// sets changed at or after `since` (UTC timestamp or date). Every set is
  /// digest-verified. Pass the previous page's next_page_token to continue.
  [[nodiscard]] wire::Page<wire::ParameterSet> ParametersSince(
      const std::string& since, const std::string& page_token = {}) const;
  /// The same page with each set's signed document and signature (for exporting them);
  /// every set digest-verified and checked by the trust policy.
  [[nodiscard]] SignedParameterPage SignedParametersSince(const std::string& since,
                                                          const std::string& page_token = {}) const;

  /// GET /v1/calibrations/{id}.
  [[nodiscard]] wire::CalibrationResource Calibration(const std::string& id) const;

  /// GET /v1/sensors/{serial}/calibrations, one page, newest first.
  [[nodiscard]] wire::Page<wire::CalibrationResource> Calibrations(
      const std::string& serial, const std::string& page_token = {}, int page_size = 0) const;

  /// GET `path` (already URL-encoded) of the server, e.g. a calibration's figures or a
  /// page asset: the body of a 200 answer. Throws ClientError for anything else.
  [[nodiscard]] std::string GetText(const std::string& path) const;

  [[nodiscard]] const ClientOptions& options() const;
  [[nodiscard]] const TrustPolicy& trust() const;

 private:
  std::shared_ptr<const detail::HttpTransport> http_;
  std::shared_ptr<const TrustPolicy> trust_;
};

/// Throws ClientError(kBadInput) naming the rule when `serial` is not
/// [A-Za-z0-9._-]{1,64} (docs/spec/api.md), before anything is sent.
void CheckSerial(const std::string& serial);

}  // namespace magcal::client
