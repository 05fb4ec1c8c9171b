// GET /v1/sensors/{serial}/parameters[?version=N] (strong ETag, 304) and
// GET /v1/parameters?updated_since=… (bulk download for production stations) and
// GET /v1/sensors (every sensor with a stored calibration, for the home page).

#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "call.h"
#include "magcal/api/signing_keys.h"
#include "magcal/common/error.h"
#include "magcal/store/store.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/signature.h"
#include "magcal/wire/validation.h"
#include "product_support.h"
#include "query.h"

namespace magcal::api::detail {
namespace {

/// A thermal set's stored temperature block (none for a calibration's set).
std::optional<wire::ThermalBlock> ThermalBlockOf(const store::ParameterSetVersion& v) {
  if (v.temperature.empty()) return std::nullopt;
  try {
    return wire::ThermalBlockFromJson(nlohmann::json::parse(v.temperature), "");
  } catch (const std::exception& e) {
    throw Error(ErrorKind::kInternal, "the stored temperature block of " + v.serial + " v" +
                                          std::to_string(v.version) +
                                          " is unreadable: " + e.what());
  }
}

wire::ParameterSet Render(const store::ParameterSetVersion& v) {
  wire::ParameterSet set = wire::MakeParameterSet(
      v.serial, v.version, v.calibration_id, store::FormatTimestamp(v.created_at),
      v.parameters.unit, v.parameters.model.matrix, v.parameters.model.offset, ThermalBlockOf(v));
  // The digest was computed when the set was stored; a mismatch means the stored
  // parameters changed under us (corruption, or a canonical form that drifted).
  if (!v.digest.empty() && v.digest != set.digest) {
    throw Error(ErrorKind::kInternal, "stored parameter digest " + v.digest + " of " + v.serial +
                                          " v" + std::to_string(v.version) +
                                          " does not match the recomputed " + set.digest);
  }
  return set;
}

/// The parameter set from the store, rendered, and remembered (read_cache.h).
std::shared_ptr<const RenderedParameters> LoadParameters(Services& s, const std::string& serial,
                                                         std::optional<std::int64_t> version) {
  const std::uint64_t generation = s.cache->Generation();
  const std::optional<store::ParameterSetVersion> found =
      version ? TimedStore(s, "find_parameters",
                           [&] { return s.store->FindParameters(serial, *version); })
              : TimedStore(s, "find_current_parameters",
                           [&] { return s.store->FindCurrentParameters(serial); });
  if (!found) {
    throw Error(ErrorKind::kNotFound,
                version ? "Sensor '" + serial + "' has no parameter set version " +
                              std::to_string(*version) + "."
                        : "Sensor '" + serial + "' has no accepted parameter set.");
  }
  const wire::ParameterSet set = Render(*found);
  auto answer = std::make_shared<RenderedParameters>();
  answer->version = found->version;
  answer->etag = wire::ParameterETag(set);
  answer->body = wire::Dump(wire::ToJson(set));
  answer->signature = SignatureOf(s, answer->body);
  if (version) {
    s.cache->PutVersion(serial, answer);
  } else {
    s.cache->PutCurrent(serial, answer, generation);
  }
  return answer;
}

}  // namespace

/// The Magcal-Signature value of a served document, empty when the server signs nothing.
std::string SignatureOf(const Services& s, std::string_view document) {
  return s.signing_keys == nullptr ? std::string()
                                   : wire::FormatSignature(s.signing_keys->Sign(document));
}

/// RFC 9110 §13.1.2: If-None-Match matches with the weak comparison; "*" matches any.
/// Views only: the path of every 304 allocates nothing here.
bool NoneMatchHits(std::string_view header, std::string_view etag) {
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    std::string_view tag = header.substr(0, comma);
    header = comma == std::string_view::npos ? std::string_view() : header.substr(comma + 1);
    while (!tag.empty() && (tag.front() == ' ' || tag.front() == '\t')) tag.remove_prefix(1);
    while (!tag.empty() && (tag.back() == ' ' || tag.back() == '\t')) tag.remove_suffix(1);
    if (tag == "*") return true;
    if (tag.substr(0, 2) == "W/") tag.remove_prefix(2);
    if (tag == etag) return true;
  }
  return false;
}

store::PageRequest PageRequestOf(const httplib::Request& req) {
  store::PageRequest page;
  WithQueryErrors([&] {
    RequireKnownParameters(req, {"page_token", "page_size"});
    if (auto size = Parameter(req, "page_size")) {
      page.page_size =
          static_cast<int>(ParseIntegerParameter("page_size", *size, 1, store::kMaxPageSize));
    }
    page.page_token = Parameter(req, "page_token").value_or("");
    return 0;
  });
  return page;
}

void HandleGetParameters(Call& call) {
  Services& s = call.services;
  const std::string serial = call.PathParam(0);
  wire::ValidateSerial(serial);
  call.state.serial = serial;
  std::optional<std::int64_t> version;
  WithQueryErrors([&] {
    RequireKnownParameters(call.req, {"version"});
    if (auto text = Parameter(call.req, "version")) {
      version =
          ParseIntegerParameter("version", *text, 1, std::numeric_limits<std::int64_t>::max());
    }
    return 0;
  });
  std::shared_ptr<const RenderedParameters> answer =
      version ? s.cache->FindVersion(serial, *version) : s.cache->FindCurrent(serial);
  if (!answer) answer = LoadParameters(s, serial, version);
  AnswerParameters(call, answer->etag, answer->signature, version.has_value(), answer->body);
}

void AnswerParameters(Call& call, const std::string& etag, const std::string& signature,
                      bool pinned, const std::string& body) {
  call.res.set_header("ETag", etag);
  // On the 304 too: it names the key of the representation the client holds.
  if (!signature.empty()) call.res.set_header(wire::kSignatureHeader, signature);
  // A pinned version never changes; the current one may at any time, so revalidate.
  call.res.set_header("Cache-Control",
                      pinned ? "private, max-age=31536000, immutable" : "private, no-cache");
  if (NoneMatchHits(call.req.get_header_value("If-None-Match"), etag)) {
    call.res.status = 304;
    return;
  }
  SendJson(call.res, 200, body);
}

void HandleBulkParameters(Call& call) {
  Services& s = call.services;
  store::PageRequest page;
  store::Timestamp since = store::FromUnixMicros(0);
  WithQueryErrors([&] {
    RequireKnownParameters(call.req, {"updated_since", "page_token", "page_size"});
    if (auto size = Parameter(call.req, "page_size")) {
      page.page_size =
          static_cast<int>(ParseIntegerParameter("page_size", *size, 1, store::kMaxPageSize));
    }
    page.page_token = Parameter(call.req, "page_token").value_or("");
    if (auto text = Parameter(call.req, "updated_since")) {
      auto t = store::ParseTimestamp(*text);
      if (!t) {
        throw Error(ErrorKind::kInvalidArgument,
                    "Query parameter 'updated_since' must be an ISO 8601 date or UTC timestamp "
                    "(2026-12-13 or 2026-12-13T08:00:00Z), got '" +
                        *text + "'.",
                    "/updated_since");
      }
      since = *t;
    }
    return 0;
  });
  const store::Page<store::ParameterSetVersion> result = WithQueryErrors([&] {
    try {
      return TimedStore(s, "list_current_parameters",
                        [&] { return s.store->ListCurrentParameters(since, page); });
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::kInvalidArgument) throw;
      throw Error(ErrorKind::kInvalidArgument, e.what(), "/page_token");
    }
  });
  // Each item is the document GET /v1/sensors/{serial}/parameters?version=N serves, with its
  // signature as a member (docs/spec/api.md §6.4).
  nlohmann::json items = nlohmann::json::array();
  for (const auto& v : result.items) {
    nlohmann::json item = wire::ToJson(Render(v));
    if (s.signing_keys != nullptr) {
      item[wire::kSignatureMember] = SignatureOf(s, wire::Dump(item));
    }
    items.push_back(std::move(item));
  }
  nlohmann::json out = {{"items", std::move(items)}};
  if (!result.next_page_token.empty()) out["next_page_token"] = result.next_page_token;
  SendJson(call.res, 200, wire::Dump(out));
  call.res.set_header("Cache-Control", "private, no-cache");
}

void HandleListSensors(Call& call) {
  Services& s = call.services;
  const store::PageRequest page = PageRequestOf(call.req);
  const store::Page<store::SensorSummary> result = WithQueryErrors([&] {
    try {
      return TimedStore(s, "list_sensors", [&] { return s.store->ListSensors(page); });
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::kInvalidArgument) throw;
      throw Error(ErrorKind::kInvalidArgument, e.what(), "/page_token");
    }
  });
  nlohmann::json items = nlohmann::json::array();
  for (const store::SensorSummary& x : result.items) {
    nlohmann::json item = {{"serial", x.serial},
                           {"first_seen", store::FormatTimestamp(x.first_seen)},
                           {"calibration_count", x.calibration_count},
                           {"accepted_count", x.accepted_count},
                           {"rejected_count", x.calibration_count - x.accepted_count},
                           {"current_version", nullptr},
                           {"current_created_at", nullptr},
                           {"latest_calibration", nullptr}};
    if (x.current_version) item["current_version"] = *x.current_version;
    if (x.latest) {
      item["latest_calibration"] = {{"id", x.latest->id},
                                    {"status", std::string(store::WireName(x.latest->status))},
                                    {"created_at", store::FormatTimestamp(x.latest->created_at)}};
    }
    if (x.current_created_at)
      item["current_created_at"] = store::FormatTimestamp(*x.current_created_at);
    items.push_back(std::move(item));
  }
  nlohmann::json out = {{"items", std::move(items)}};
  if (!result.next_page_token.empty()) out["next_page_token"] = result.next_page_token;
  SendJson(call.res, 200, out.dump());
  call.res.set_header("Cache-Control", "private, no-cache");
}

void HandleSigningKeys(Call& call) {
  const wire::SigningKeyList none;
  const wire::SigningKeyList& keys =
      call.services.signing_keys == nullptr ? none : call.services.signing_keys->Public();
  SendJson(call.res, 200, wire::Dump(wire::ToJson(keys)));
  call.res.set_header("Cache-Control", "no-cache");
}

}  // namespace magcal::api::detail
