#include "magcal/client/client.h"

#include <sstream>

#include "http_transport.h"
#include "magcal/common/digest.h"
#include "magcal/wire/gzip.h"
#include "magcal/wire/validation.h"

namespace magcal::client {
namespace {

using detail::HttpRequest;
using detail::HttpResponse;
using detail::UrlEncode;

std::string FormatDouble(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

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

wire::ParameterSet VerifiedSet(std::string_view body, const std::string& what) {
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

}  // namespace

void CheckSerial(const std::string& serial) {
  if (!wire::IsValidSerial(serial)) {
    throw ClientError(
        FailureKind::kBadInput,
        "serial \"" + serial + "\" is not valid: use 1 to 64 of the characters A-Z a-z 0-9 . _ -");
  }
}

Client::Client(ClientOptions options)
    : http_(std::make_shared<const detail::HttpTransport>(std::move(options))) {}
Client::~Client() = default;
Client::Client(const Client&) = default;
Client& Client::operator=(const Client&) = default;
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;

const ClientOptions& Client::options() const { return http_->options(); }

wire::FieldAnswer Client::Field(const FieldRequest& request) const {
  wire::QueryParams query{{"latitude_deg", FormatDouble(request.latitude_deg)},
                          {"longitude_deg", FormatDouble(request.longitude_deg)},
                          {"altitude_m", FormatDouble(request.altitude_m)},
                          {"date", request.date},
                          {"model", request.model}};
  HttpRequest http_request;
  http_request.path = "/v1/field" + QueryString(query);
  const HttpResponse response = http_->Send(http_request);
  if (response.status != 200) throw ErrorFromResponse(response, "GET /v1/field");
  return ParseAnswer(response, "field answer",
                     [](const std::string& body) { return wire::ParseFieldAnswer(body); });
}

SubmitResult Client::Submit(const std::string& serial, const Submission& submission) const {
  CheckSerial(serial);
  SubmitResult result;
  result.idempotency_key =
      submission.idempotency_key.empty() ? RandomHex(16) : submission.idempotency_key;

  HttpRequest request;
  request.method = "POST";
  request.path = "/v1/sensors/" + serial + "/calibrations";
  if (submission.format == Submission::Format::kCsv) {
    request.path += QueryString(submission.query);
    request.content_type = "text/csv";
  } else {
    request.content_type = "application/json";
  }
  request.headers.emplace("Idempotency-Key", result.idempotency_key);
  request.headers.emplace("Accept", "application/json");
  if (submission.gzip) {
    request.body = wire::GzipCompress(submission.body);
    request.headers.emplace("Content-Encoding", "gzip");
  } else {
    request.body = submission.body;
  }
  request.safe_to_repeat = true;  // the Idempotency-Key makes a repeat harmless
  request.progress = submission.progress;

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

/// The cache's entry for the request; a damaged or tampered entry is a miss, never an answer.
std::optional<CachedAnswer> VerifiedEntry(const ParameterCache& cache, const std::string& serial,
                                          std::optional<long long> version,
                                          const std::string& what) {
  std::optional<CachedAnswer> cached = cache.Load(serial, version);
  if (cached) {
    try {
      (void)VerifiedSet(cached->body, "cached " + what);
    } catch (const ClientError&) {
      cached.reset();
    }
  }
  return cached;
}

}  // namespace

ParametersResult Client::Parameters(const std::string& serial,
                                    std::optional<long long> version) const {
  CheckSerial(serial);
  const std::string what =
      "parameter set of " + serial + (version ? " version " + std::to_string(*version) : "");
  std::optional<ParameterCache> cache;
  std::optional<CachedAnswer> cached;
  if (!options().cache_dir.empty()) {
    cache.emplace(options().cache_dir, options().server_url);
    cached = VerifiedEntry(*cache, serial, version, what);
  }

  HttpRequest request;
  request.path = "/v1/sensors/" + serial + "/parameters" +
                 (version ? "?version=" + std::to_string(*version) : "");
  if (cached && !cached->etag.empty()) request.headers.emplace("If-None-Match", cached->etag);

  auto from_cache = [&](ParameterSource source, std::string reason) {
    ParametersResult result;
    result.set = VerifiedSet(cached->body, "cached " + what);
    result.body = cached->body;
    result.etag = cached->etag;
    result.source = source;
    result.fetched_at = cached->fetched_at;
    result.offline_reason = std::move(reason);
    return result;
  };

  HttpResponse response;
  try {
    response = http_->Send(request);
  } catch (const ClientError& e) {
    if (e.kind() == FailureKind::kUnreachable && cached) {
      return from_cache(ParameterSource::kCache, e.what());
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
    cache->Store(serial, version, *cached);
    return from_cache(ParameterSource::kRevalidated, {});
  }
  if ((response.status == 502 || response.status == 503 || response.status == 504) && cached) {
    return from_cache(
        ParameterSource::kCache,
        "server " + options().server_url + " answered HTTP " + std::to_string(response.status));
  }
  if (response.status != 200) throw ErrorFromResponse(response, "GET " + request.path);

  ParametersResult result;
  result.set = VerifiedSet(response.body, "the server's " + what);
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
  if (cache) {
    const CachedAnswer entry{result.body, result.etag, result.fetched_at};
    cache->Store(serial, version, entry);
    // The current set is also that version, for a later pinned request.
    if (!version) cache->Store(serial, result.set.version, entry);
  }
  return result;
}

wire::Page<wire::ParameterSet> Client::ParametersSince(const std::string& since,
                                                       const std::string& page_token) const {
  wire::QueryParams query{{"updated_since", since}};
  if (!page_token.empty()) query.emplace("page_token", page_token);
  HttpRequest request;
  request.path = "/v1/parameters" + QueryString(query);
  const HttpResponse response = http_->Send(request);
  if (response.status != 200) throw ErrorFromResponse(response, "GET /v1/parameters");
  auto page = ParseAnswer(response, "parameter page",
                          [](const std::string& body) { return wire::ParseParameterPage(body); });
  for (const wire::ParameterSet& set : page.items) {
    if (!wire::VerifyParameterDigest(set)) {
      throw ClientError(FailureKind::kServerError,
                        "the server's parameter set of " + set.serial + " version " +
                            std::to_string(set.version) +
                            " fails digest verification; refusing the page");
    }
  }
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
