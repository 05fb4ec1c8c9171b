// magcal sync --since T DIR: bulk download of the current parameter sets that
// changed since T (GET /v1/parameters?updated_since=T), for a production line.
// Writes DIR/<serial>.json (usable by 'magcal apply'), optionally
// DIR/<serial>.h, and DIR/index.csv with one row per sensor written.

#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "cli.h"
#include "formats.h"
#include "magcal/wire/signature.h"
#include "magcal/wire/validation.h"

namespace magcal::cli {
namespace {

struct SyncOptions {
  std::string since;
  std::string dir;
  bool c_headers = false;
  std::vector<std::string> products;
};

/// --product P…: each product's current effective set through the client's cache (verified,
/// offline from the cache), into DIR/<product>.json as 'magcal params --product' writes it.
ExitCode SyncProducts(const SyncOptions& o, const GlobalOptions& global) {
  const client::Client client = global.MakeClient();
  std::vector<client::ParametersResult> sets;
  for (const std::string& p : o.products)
    sets.push_back(client.Parameters(p, std::nullopt, client::SetOwner::kProduct));
  std::string index = ParametersCsvHeader();
  int offline = 0;
  for (const client::ParametersResult& r : sets) {
    const std::filesystem::path base = std::filesystem::path(o.dir) / r.set.serial;
    WriteOutput(base.string() + ".json", wire::SignedFileText(r.body, r.signature));
    if (o.c_headers) WriteOutput(base.string() + ".h", ParametersCHeader(r.set));
    index += ParametersCsvRow(r.set);
    if (r.source == client::ParameterSource::kCache) ++offline;
    if (r.factory_moved_on) {
      Warn("product " + r.set.serial + ": the factory set of its sensor has moved on to version " +
           std::to_string(*r.factory_moved_on) + "; a new installation is due");
    }
  }
  WriteOutput((std::filesystem::path(o.dir) / "index.csv").string(), index);
  if (offline > 0) {
    Warn("OFFLINE: " + std::to_string(offline) + " of " + std::to_string(sets.size()) +
         " effective sets answered from the cache");
  }
  Note(global, "synced " + std::to_string(sets.size()) +
                   " product effective sets (every digest verified) into " + o.dir);
  return ExitCode::kOk;
}

ExitCode Run(const SyncOptions& o, const GlobalOptions& global) {
  if (!o.products.empty()) {
    if (!o.since.empty()) BadInput("--since and --product do not go together");
    std::error_code ec;
    std::filesystem::create_directories(o.dir, ec);
    if (ec) BadInput("cannot create " + o.dir + ": " + ec.message());
    return SyncProducts(o, global);
  }
  if (o.since.empty()) BadInput("--since (or --product) is required");
  if (!wire::IsIsoDateOrTimestamp(o.since)) {
    BadInput("--since \"" + o.since +
             "\" is not a date (YYYY-MM-DD) or UTC timestamp "
             "(YYYY-MM-DDThh:mm:ssZ)");
  }
  std::error_code ec;
  std::filesystem::create_directories(o.dir, ec);
  if (ec) BadInput("cannot create " + o.dir + ": " + ec.message());

  const client::Client client = global.MakeClient();
  // Newest version per serial (a set may appear on two pages if it changed meanwhile).
  // Every page is verified (digests, signatures) before any file is written.
  std::map<std::string, client::SignedParameterSet> sets;
  std::string token;
  int pages = 0;
  do {
    client::SignedParameterPage page = client.SignedParametersSince(o.since, token);
    ++pages;
    for (client::SignedParameterSet& item : page.items) {
      const std::string serial = item.set.serial;
      auto [it, inserted] = sets.emplace(serial, item);
      if (!inserted && item.set.version > it->second.set.version) it->second = std::move(item);
    }
    token = page.next_page_token.value_or("");
  } while (!token.empty());

  std::string index = ParametersCsvHeader();
  for (const auto& [serial, item] : sets) {
    const wire::ParameterSet& set = item.set;
    client::CheckSerial(serial);  // it names a file below
    const std::filesystem::path base = std::filesystem::path(o.dir) / serial;
    WriteOutput(base.string() + ".json", wire::SignedFileText(item.document, item.signature));
    if (o.c_headers) WriteOutput(base.string() + ".h", ParametersCHeader(set));
    index += ParametersCsvRow(set);
    if (set.temperature) {
      Warn(serial +
           " is a thermal parameter set: its index.csv row holds M and c at T0 "
           "only; apply " +
           serial + ".json at the sensor's temperature");
    }
  }
  WriteOutput((std::filesystem::path(o.dir) / "index.csv").string(), index);
  Note(global, "synced " + std::to_string(sets.size()) + " parameter sets updated since " +
                   o.since + " (" + std::to_string(pages) + (pages == 1 ? " page" : " pages") +
                   ", every digest verified" +
                   (client.trust().has_trust_file() ? std::string(", every signature checked")
                                                    : std::string()) +
                   ") into " + o.dir);
  return ExitCode::kOk;
}

}  // namespace

Action AddSyncCommand(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<SyncOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sync",
      "Download every current parameter set updated since a time into a directory "
      "(<serial>.json, index.csv) for a production line");
  cmd->add_option("--since", o->since,
                  "Date or UTC timestamp, e.g. 2026-12-01 or 2026-12-13T08:00:00Z");
  cmd->add_option("--product", o->products,
                  "Instead of --since: these products' current effective sets (repeatable)");
  cmd->add_option("DIR", o->dir, "Target directory (created if missing)")->required();
  cmd->add_flag("--c-headers", o->c_headers, "Also write <serial>.h C headers");
  return [o, &global]() { return Run(*o, global); };
}

}  // namespace magcal::cli
