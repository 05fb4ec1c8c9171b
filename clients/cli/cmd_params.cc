// magcal params SERIAL [--product]: a production station's download of the current (or a
// pinned) parameter set of a sensor, or a product's effective set, digest-verified, from the
// server or, when the server is unreachable, from the on-disk cache (and it says so on stderr).

#include <memory>

#include "cli.h"
#include "formats.h"
#include "magcal/wire/signature.h"

namespace magcal::cli {
namespace {

struct ParamsOptions {
  std::string serial;
  std::optional<long long> version;
  std::string format = "json";
  std::string output = "-";
  bool product = false;
};

ExitCode Run(const ParamsOptions& o, const GlobalOptions& global) {
  const client::ParametersResult result = global.MakeClient().Parameters(
      o.serial, o.version, o.product ? client::SetOwner::kProduct : client::SetOwner::kSensor);
  const std::string what =
      std::string(o.product ? "effective set of product " : "parameter set of ") +
      result.set.serial + " version " + std::to_string(result.set.version) + " (" +
      result.set.digest + ")";
  if (result.factory_moved_on) {
    // Always said: the set is still good, but a new installation is due.
    Warn("the factory set of the sensor in product " + result.set.serial +
         " has moved on to version " + std::to_string(*result.factory_moved_on) +
         "; this effective set is unchanged and stays so until a new installation is stored");
  }
  switch (result.source) {
    case client::ParameterSource::kServer:
      Note(global, what + ": from the server, digest verified" +
                       (result.signed_by.empty() ? std::string()
                                                 : ", signature by key " + result.signed_by));
      break;
    case client::ParameterSource::kRevalidated:
      Note(global, what + ": unchanged on the server (304), answered from the cache");
      break;
    case client::ParameterSource::kCache:
      // Always said, even with --quiet: the answer may be stale.
      Warn("OFFLINE: " + result.offline_reason + "; answered from the cache: " + what +
           ", last confirmed by the server at " + result.fetched_at);
      break;
  }
  std::string text;
  if (o.format == "csv") {
    RefuseThermalInCsv(result.set);
    text = ParametersCsvHeader() + ParametersCsvRow(result.set);
  } else if (o.format == "c-header") {
    text = ParametersCHeader(result.set);
  } else {
    // The answer with its signature as a member: 'magcal apply' verifies it offline.
    text = wire::SignedFileText(result.body, result.signature);
  }
  WriteOutput(o.output, text);
  return ExitCode::kOk;
}

}  // namespace

Action AddParamsCommand(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ParamsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "params",
      "Download the current (or a pinned) parameter set of a sensor, digest-verified; answers "
      "from the on-disk cache when the server is unreachable");
  cmd->add_option("SERIAL", o->serial, "Sensor serial number (a product's with --product)")
      ->required();
  cmd->add_flag("--product", o->product,
                "SERIAL is a product's: its effective set (installation on a factory set)");
  cmd->add_option("--version", o->version, "Pin this version instead of the current one")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--format", o->format,
                  "json (the service's answer, usable by 'magcal apply'), csv or c-header")
      ->check(CLI::IsMember({"json", "csv", "c-header"}))
      ->capture_default_str();
  cmd->add_option("-o,--output", o->output, "Output file ('-' = stdout)")->capture_default_str();
  return [o, &global]() { return Run(*o, global); };
}

}  // namespace magcal::cli
