#include "magcal/client/client.h"

#include <cstdlib>

#include "http_transport.h"
#include "magcal/common/digest.h"
#include "magcal/common/number_format.h"
#include "magcal/wire/gzip.h"
#include "magcal/wire/signature.h"
#include "magcal/wire/validation.h"

namespace magcal::client {
namespace {

using detail::HttpRequest;
using detail::HttpResponse;
using detail::UrlEncode;

std::string QueryString(const wire::QueryParams& query) {
  std::string out;
  for (const auto& [name, value] : query) {
    out += out.empty() ? "?" : "&";
    out += UrlEncode(name) + "=" + UrlEncode(value);
  }
  return out;
}

// One sentence from an error answer: the service's problem+json when there is
// one (title, detail, the first located error), else the bare status.
ClientError ErrorFromResponse(const HttpResponse& response, const std::string& action) {
  std::string message = action + " failed: HTTP " + std::to_string(response.status);
  try {
    const wire::Problem problem = wire::ParseProblem(response.body);
    if (!problem.title.empty()) message += " " + problem.title;
    if (!problem.detail.empty()) message += ": " + problem.detail;
    if (!problem.errors.empty()) {
      const auto& first = problem.errors.front();
      const std::string& where = first.pointer.empty() ? first.parameter : first.pointer;
      // The detail often already is the first error's sentence.
      if (problem.detail.find(first.message) == std::string::npos) {
        message += " (" + (where.empty() ? std::string() : where + ": ") + first.message + ")";
      }
      const std::size_t more = problem.errors.size() - 1 + problem.errors_omitted;
      if (more > 0) message += " [+" + std::to_string(more) + " more problems]";
    }
  } catch (const magcal::Error&) {
    // Not problem+json (a proxy's page, say): the status is all we can tell.
  } catch (const std::exception&) {
  }
  if (response.status == 401) message += " (set --key or MAGCAL_KEY to a valid API key)";
  if (!response.request_id.empty()) message += " [request " + response.request_id + "]";
  return ClientError(FailureKindOfStatus(response.status), message, response.status,
                     response.request_id);
}

// Parses a successful answer with a wire parser; a malformed answer is the
// server's fault, not the operator's.
template <typename Parse>
auto ParseAnswer(const HttpResponse& response, const std::string& what, Parse parse) {
  try {
    return parse(response.body);
  } catch (const std::exception& e) {
    throw ClientError(FailureKind::kServerError,
                      "the server's " + what + " is malformed: " + e.what(), response.status,
                      response.request_id);
  }
}

wire::ParameterSet DigestVerifiedSet(std::string_view body, const std::string& what) {
  wire::ParameterSet set;
  try {
    set = wire::ParseParameterSet(body);
  } catch (const std::exception& e) {
    throw ClientError(FailureKind::kServerError, what + " is malformed: " + e.what());
  }
  if (!wire::VerifyParameterDigest(set)) {
    throw ClientError(FailureKind::kServerError, what + " fails digest verification (it says " +
                                                     set.digest + ", its content gives " +
                                                     wire::ParameterDigest(set) +
                                                     "); refusing to use it");
  }
  return set;
}

/// Digest, then signature (TrustPolicy::Check); `signed_by` receives the verifying key id.
wire::ParameterSet VerifiedSet(const TrustPolicy& trust, std::string_view body,
                               const std::string& signature, const std::string& what,
                               std::string* signed_by = nullptr) {
  wire::ParameterSet set = DigestVerifiedSet(body, what);
  const std::string key = trust.Check(body, signature, what);
  if (signed_by != nullptr) *signed_by = key;
  return set;
}

}  // namespace

void CheckSerial(const std::string& serial) {
  if (!wire::IsValidSerial(serial)) {
    throw ClientError(
        FailureKind::kBadInput,
        "serial \"" + serial + "\" is not valid: use 1 to 64 of the characters A-Z a-z 0-9 . _ -");
  }
}

Client::Client(ClientOptions options)
    : http_(std::make_shared<const detail::HttpTransport>(std::move(options))),
      trust_(std::make_shared<const TrustPolicy>(TrustPolicy::FromOptions(http_->options()))) {}
Client::~Client() = default;
Client::Client(const Client&) = default;
Client& Client::operator=(const Client&) = default;
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;

const ClientOptions& Client::options() const { return http_->options(); }
const TrustPolicy& Client::trust() const { return *trust_; }

wire::FieldAnswer Client::Field(const FieldRequest& request) const {
  wire::QueryParams query{{"latitude_deg", FormatShortest(request.latitude_deg)},
                          {"longitude_deg", FormatShortest(request.longitude_deg)},
                          {"altitude_m", FormatShortest(request.altitude_m)},
                          {"date", request.date},
                          {"model", request.model}};
  HttpRequest http_request;
  http_request.path = "/v1/field" + QueryString(query);
  const HttpResponse response = http_->Send(http_request);
  if (response.status != 200) throw ErrorFromResponse(response, "GET /v1/field");
  return ParseAnswer(response, "field answer",
                     [](const std::string& body) { return wire::ParseFieldAnswer(body); });
}

namespace {

/// A POST of a body of samples (JSON, or CSV with its query), gzip unless turned off, with
/// `extra` appended to the query.
HttpRequest PostOf(const std::string& path, const Submission& submission,
                   const wire::QueryParams& extra) {
  HttpRequest request;
  request.method = "POST";
  wire::QueryParams query = extra;
  if (submission.format == Submission::Format::kCsv) {
    query.insert(submission.query.begin(), submission.query.end());
    request.content_type = "text/csv";
  } else {
    request.content_type = "application/json";
  }
  request.path = path + QueryString(query);
  request.headers.emplace("Accept", "application/json");
  if (submission.gzip) {
    request.body = wire::GzipCompress(submission.body);
    request.headers.emplace("Content-Encoding", "gzip");
  } else {
    request.body = submission.body;
  }
  request.progress = submission.progress;
  request.safe_to_repeat = false;  // a repeat would store a second record
  return request;
}

}  // namespace

CheckResult Client::SubmitCheck(SetOwner owner, const std::string& serial,
                                const Submission& submission,
                                const wire::QueryParams& query) const {
  CheckSerial(serial);
  const std::string path =
      std::string(owner == SetOwner::kProduct ? "/v1/products/" : "/v1/sensors/") + serial +
      "/checks";
  // Not repeated on a lost answer: a repeat would store a second check.
  const HttpResponse response = http_->Send(PostOf(path, submission, query));
  if (response.status != 201) throw ErrorFromResponse(response, "POST " + path);
  CheckResult result;
  result.body = response.body;
  const nlohmann::json doc = nlohmann::json::parse(response.body, nullptr, false);
  if (!doc.is_object() || !doc.contains("passed") || !doc["passed"].is_boolean()) {
    throw ClientError(FailureKind::kServerError,
                      "the answer of POST " + path + " is not a check (no boolean 'passed')");
  }
  result.passed = doc["passed"].get<bool>();
  for (const auto& r : doc.value("reasons", nlohmann::json::array()))
    if (r.is_string()) result.reasons.push_back(r.get<std::string>());
  return result;
}

SubmitResult Client::Submit(const std::string& serial, const Submission& submission) const {
  CheckSerial(serial);
  SubmitResult result;
  result.idempotency_key =
      submission.idempotency_key.empty() ? RandomHex(16) : submission.idempotency_key;

  HttpRequest request = PostOf("/v1/sensors/" + serial + "/calibrations", submission, {});
  request.headers.emplace("Idempotency-Key", result.idempotency_key);
  request.safe_to_repeat = true;  // the Idempotency-Key makes a repeat harmless

  const HttpResponse response = http_->Send(request);
  if (response.status != 200 && response.status != 201) {
    throw ErrorFromResponse(response, "POST " + request.path.substr(0, request.path.find('?')));
  }
  result.calibration = ParseAnswer(response, "calibration answer", [](const std::string& body) {
    return wire::ParseCalibrationResource(body);
  });
  result.body = response.body;
  result.http_status = response.status;
  result.accepted = result.calibration.status == "accepted";
  result.location = response.Header("Location");
  result.attempts = response.attempts;
  return result;
}

namespace {

/// The cache's entry for the request. A damaged, tampered or untrusted entry is never an
/// answer: it is a miss, and its refusal is kept for when the server cannot be reached.
struct CacheLookup {
  std::optional<CachedAnswer> entry;
  std::optional<ClientError> refused;
};
CacheLookup VerifiedEntry(const ParameterCache& cache, const TrustPolicy& trust,
                          const std::string& key, const std::string& serial,
                          std::optional<long long> version, const std::string& what) {
  CacheLookup lookup;
  lookup.entry = cache.Load(key, version);
  if (lookup.entry) {
    const std::string where = "the cached " + what + " in " + cache.PathFor(key, version).string();
    try {
      const wire::ParameterSet set =
          VerifiedSet(trust, lookup.entry->body, lookup.entry->signature, where);
      // A genuine set of another sensor or version copied over this entry.
      if (set.serial != serial || (version && set.version != *version)) {
        throw ClientError(FailureKind::kUntrusted, where + " holds the set of " + set.serial +
                                                       " version " + std::to_string(set.version) +
                                                       "; refusing to use it");
      }
    } catch (const ClientError& e) {
      lookup.refused = e;
      lookup.entry.reset();
    }
  }
  return lookup;
}

/// Magcal-Factory-Moved-On of a product's answer (docs/spec/api.md §11.3), if sent.
std::optional<long long> MovedOnHeader(const HttpResponse& response) {
  const std::string header = response.Header("Magcal-Factory-Moved-On");
  if (header.empty()) return std::nullopt;
  return std::atoll(header.c_str());
}

/// A 200 parameter answer: verified (digest, signature, the set asked for), then cached.
ParametersResult FreshParameters(const TrustPolicy& trust, const HttpResponse& response,
                                 const std::string& key, const std::string& serial,
                                 std::optional<long long> version, const std::string& what,
                                 const ParameterCache* cache) {
  ParametersResult result;
  result.signature = response.Header(wire::kSignatureHeader);
  result.set = VerifiedSet(trust, response.body, result.signature, "the server's " + what,
                           &result.signed_by);
  if (result.set.serial != serial || (version && result.set.version != *version)) {
    throw ClientError(FailureKind::kServerError, "the server answered the parameter set of " +
                                                     result.set.serial + " version " +
                                                     std::to_string(result.set.version) +
                                                     " when asked for " + what);
  }
  result.body = response.body;
  result.etag = response.Header("ETag");
  result.source = ParameterSource::kServer;
  result.fetched_at = UtcNowIso();
  if (cache != nullptr) {
    result.factory_moved_on = MovedOnHeader(response);
    const CachedAnswer entry{result.body, result.etag, result.fetched_at, result.signature,
                             result.factory_moved_on};
    cache->Store(key, version, entry);
    // The current set is also that version, for a later pinned request.
    if (!version) cache->Store(key, result.set.version, entry);
  }
  return result;
}

/// What the offline answer says of its product's factory set: the last header the server sent
/// (kept in the cache entry), else the cached body's lineage. Nothing for a sensor's set.
std::optional<long long> CachedMovedOn(const CachedAnswer& cached) {
  if (cached.factory_moved_on) return cached.factory_moved_on;
  const nlohmann::json doc = nlohmann::json::parse(cached.body, nullptr, false);
  const auto l = doc.is_object() ? doc.find("lineage") : doc.end();
  if (doc.is_object() && l != doc.end() && l->is_object() && l->value("factory_moved_on", false) &&
      l->contains("factory_current_version") && (*l)["factory_current_version"].is_number()) {
    return (*l)["factory_current_version"].get<long long>();
  }
  return std::nullopt;
}

}  // namespace

ParametersResult Client::Parameters(const std::string& serial,
                                    std::optional<long long> version) const {
  return Parameters(serial, version, SetOwner::kSensor);
}

ParametersResult Client::Parameters(const std::string& serial, std::optional<long long> version,
                                    SetOwner owner) const {
  CheckSerial(serial);
  const bool product = owner == SetOwner::kProduct;
  const std::string what =
      std::string(product ? "effective set of product " : "parameter set of ") + serial +
      (version ? " version " + std::to_string(*version) : "");
  // A product's entries live apart: '@' is in no serial (docs/spec/api.md §1.4).
  const std::string key = product ? "product@" + serial : serial;
  std::optional<ParameterCache> cache;
  std::optional<CachedAnswer> cached;
  std::optional<ClientError> cache_refused;
  if (!options().cache_dir.empty()) {
    cache.emplace(options().cache_dir, options().server_url);
    CacheLookup lookup = VerifiedEntry(*cache, *trust_, key, serial, version, what);
    cached = std::move(lookup.entry);
    cache_refused = std::move(lookup.refused);
  }

  HttpRequest request;
  request.path = std::string(product ? "/v1/products/" : "/v1/sensors/") + serial + "/parameters" +
                 (version ? "?version=" + std::to_string(*version) : "");
  if (cached && !cached->etag.empty()) request.headers.emplace("If-None-Match", cached->etag);

  auto from_cache = [&](ParameterSource source, std::string reason) {
    ParametersResult result;
    result.set =
        VerifiedSet(*trust_, cached->body, cached->signature, "cached " + what, &result.signed_by);
    result.body = cached->body;
    result.etag = cached->etag;
    result.signature = cached->signature;
    result.source = source;
    result.fetched_at = cached->fetched_at;
    result.offline_reason = std::move(reason);
    result.factory_moved_on = CachedMovedOn(*cached);
    return result;
  };

  HttpResponse response;
  try {
    response = http_->Send(request);
  } catch (const ClientError& e) {
    if (e.kind() == FailureKind::kUnreachable && cached) {
      return from_cache(ParameterSource::kCache, e.what());
    }
    if (e.kind() == FailureKind::kUnreachable && cache_refused) {
      throw ClientError(cache_refused->kind(),
                        std::string(e.what()) + ", and " + cache_refused->what());
    }
    if (e.kind() == FailureKind::kUnreachable && cache) {
      throw ClientError(
          e.kind(),
          std::string(e.what()) + "; no cached " + what + " in " + options().cache_dir.string(), 0,
          e.request_id());
    }
    throw;
  }
  if (response.status == 304 && cached) {
    cached->fetched_at = UtcNowIso();
    cached->factory_moved_on = MovedOnHeader(response);
    cache->Store(key, version, *cached);
    return from_cache(ParameterSource::kRevalidated, {});
  }
  if ((response.status == 502 || response.status == 503 || response.status == 504) && cached) {
    return from_cache(
        ParameterSource::kCache,
        "server " + options().server_url + " answered HTTP " + std::to_string(response.status));
  }
  if (response.status != 200) throw ErrorFromResponse(response, "GET " + request.path);
  return FreshParameters(*trust_, response, key, serial, version, what, cache ? &*cache : nullptr);
}

SignedParameterPage Client::SignedParametersSince(const std::string& since,
                                                  const std::string& page_token) const {
  wire::QueryParams query{{"updated_since", since}};
  if (!page_token.empty()) query.emplace("page_token", page_token);
  HttpRequest request;
  request.path = "/v1/parameters" + QueryString(query);
  const HttpResponse response = http_->Send(request);
  if (response.status != 200) throw ErrorFromResponse(response, "GET /v1/parameters");
  // The page's shape by the wire parser; each item's signed bytes by SplitSigned.
  const auto page = ParseAnswer(response, "parameter page", [](const std::string& body) {
    return wire::ParseParameterPage(body);
  });
  const nlohmann::json doc = nlohmann::json::parse(response.body);
  SignedParameterPage out;
  out.next_page_token = page.next_page_token;
  for (std::size_t i = 0; i < page.items.size(); ++i) {
    const wire::SignedDocument signed_doc =
        ParseAnswer(response, "parameter page",
                    [&](const std::string&) { return wire::SplitSigned(doc["items"][i]); });
    const wire::ParameterSet& set = page.items[i];
    SignedParameterSet item;
    item.set = VerifiedSet(
        *trust_, signed_doc.document, signed_doc.signature_text,
        "the server's parameter set of " + set.serial + " version " + std::to_string(set.version),
        &item.signed_by);
    item.document = signed_doc.document;
    item.signature = signed_doc.signature_text;
    out.items.push_back(std::move(item));
  }
  return out;
}

wire::Page<wire::ParameterSet> Client::ParametersSince(const std::string& since,
                                                       const std::string& page_token) const {
  SignedParameterPage signed_page = SignedParametersSince(since, page_token);
  wire::Page<wire::ParameterSet> page;
  for (SignedParameterSet& item : signed_page.items) page.items.push_back(std::move(item.set));
  page.next_page_token = std::move(signed_page.next_page_token);
  return page;
}

wire::CalibrationResource Client::Calibration(const std::string& id) const {
  HttpRequest request;
  request.path = "/v1/calibrations/" + UrlEncode(id);
  const HttpResponse response = http_->Send(request);
  if (response.status != 200) throw ErrorFromResponse(response, "GET " + request.path);
  return ParseAnswer(response, "calibration answer",
                     [](const std::string& body) { return wire::ParseCalibrationResource(body); });
}

std::string Client::GetText(const std::string& path) const {
  HttpRequest request;
  request.path = path;
  const HttpResponse response = http_->Send(request);
  if (response.status != 200) throw ErrorFromResponse(response, "GET " + request.path);
  return response.body;
}

wire::Page<wire::CalibrationResource> Client::Calibrations(const std::string& serial,
                                                           const std::string& page_token,
                                                           int page_size) const {
  CheckSerial(serial);
  wire::QueryParams query;
  if (!page_token.empty()) query.emplace("page_token", page_token);
  if (page_size > 0) query.emplace("page_size", std::to_string(page_size));
  HttpRequest request;
  request.path = "/v1/sensors/" + serial + "/calibrations" + QueryString(query);
  const HttpResponse response = http_->Send(request);
  if (response.status != 200) {
    throw ErrorFromResponse(response, "GET /v1/sensors/" + serial + "/calibrations");
  }
  return ParseAnswer(response, "calibration page",
                     [](const std::string& body) { return wire::ParseCalibrationPage(body); });
}

}  // namespace magcal::client
