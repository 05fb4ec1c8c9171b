// GET /v1/products/{product}/parameters[?version=N] (docs/spec/api.md §11.3): a product's
// effective set, served as a sensor's set is (the same document, digest, strong ETag, 304),
// with its lineage: the installation and the factory set it was built on, and whether the
// sensor's factory set has moved on since (it never changes the product's set by itself).

#include <limits>
#include <nlohmann/json.hpp>

#include "call.h"
#include "magcal/common/error.h"
#include "magcal/store/store.h"
#include "magcal/wire/resources.h"
#include "magcal/wire/signature.h"
#include "magcal/wire/validation.h"
#include "product_support.h"
#include "query.h"

namespace magcal::api::detail {
namespace {

/// The lineage member, and the sensor's current factory version when it is newer.
nlohmann::json Lineage(Services& s, const store::InstallationRecord& i,
                       std::optional<std::int64_t>& moved_to) {
  const auto sensor =
      TimedStore(s, "find_sensor", [&] { return s.store->FindSensor(i.sensor_serial); });
  const std::optional<std::int64_t> current = sensor ? sensor->current_version : std::nullopt;
  if (current && *current > i.factory_version) moved_to = current;
  nlohmann::json l = {{"installation_id", i.id},
                      {"installation_version", *i.version},
                      {"installed_at", store::FormatTimestamp(i.created_at)},
                      {"sensor_serial", i.sensor_serial},
                      {"factory_calibration_id", i.factory_calibration_id},
                      {"factory_version", i.factory_version},
                      {"factory_current_version", current ? nlohmann::json(*current) : nullptr},
                      {"factory_moved_on", moved_to.has_value()},
                      {"note", nullptr}};
  if (moved_to) {
    l["note"] = "The factory set of sensor " + i.sensor_serial + " has moved on to version " +
                std::to_string(*moved_to) + "; this effective set is still built on version " +
                std::to_string(i.factory_version) +
                " and stays so until a new installation of the product is stored.";
  }
  return l;
}

}  // namespace

void HandleGetProductParameters(Call& call) {
  Services& s = call.services;
  const std::string product = call.PathParam(0);
  wire::ValidateSerial(product);
  call.state.serial = product;
  std::optional<std::int64_t> version;
  WithQueryErrors([&] {
    RequireKnownParameters(call.req, {"version"});
    return 0;
  });
  version = VersionParameter(call.req, "version");
  const auto found = TimedStore(s, "find_installation",
                                [&] { return s.store->FindInstallation(product, version); });
  if (!found) {
    throw Error(ErrorKind::kNotFound,
                version ? "Product '" + product + "' has no effective set version " +
                              std::to_string(*version) + "."
                        : "Product '" + product + "' has no accepted installation.");
  }
  const wire::ParameterSet set = wire::MakeParameterSet(
      product, *found->version, found->id, store::FormatTimestamp(found->created_at),
      found->effective.unit, found->effective.model.matrix, found->effective.model.offset);
  if (set.digest != found->parameter_digest) {
    throw Error(ErrorKind::kInternal, "stored digest " + found->parameter_digest + " of product " +
                                          product + " does not match the recomputed " + set.digest);
  }
  std::optional<std::int64_t> moved_to;
  nlohmann::json doc = wire::ToJson(set);
  doc["lineage"] = Lineage(s, *found, moved_to);
  const std::string body = wire::Dump(doc);
  // On the 304 too: a client holding the set learns that the factory set moved on.
  if (moved_to) call.res.set_header("Magcal-Factory-Moved-On", std::to_string(*moved_to));
  AnswerParameters(call, wire::ParameterETag(set), SignatureOf(s, body), version.has_value(), body);
}

}  // namespace magcal::api::detail
