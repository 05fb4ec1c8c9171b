// magcal field: the site field the service computes (GET /v1/field).

#include <iostream>
#include <memory>

#include "cli.h"

namespace magcal::cli {
namespace {

struct FieldOptions {
  SiteOptions site;
  bool json = false;
};

std::string Signed(double value, int decimals) {
  return (value >= 0.0 ? "+" : "") + FormatFixed(value, decimals);
}

std::string Render(const wire::FieldAnswer& f) {
  std::string out;
  out += "Site field, " + f.model + " at " + f.date + " (decimal year " +
         FormatFixed(f.decimal_year, 3) + "): latitude " + FormatFixed(f.latitude_deg, 4) +
         " deg, longitude " + FormatFixed(f.longitude_deg, 4) + " deg, altitude " +
         FormatFixed(f.altitude_m, 1) + " m\n";
  out += "  north (X)    " + FormatFixed(f.north_nT, 1) + " nT\n";
  out += "  east (Y)     " + FormatFixed(f.east_nT, 1) + " nT\n";
  out += "  down (Z)     " + FormatFixed(f.down_nT, 1) + " nT\n";
  out += "  horizontal   " + FormatFixed(f.horizontal_nT, 1) + " nT\n";
  out += "  total (F)    " + FormatFixed(f.total_nT, 1) + " nT\n";
  out += "  inclination  " + FormatFixed(f.inclination_deg, 3) + " deg (positive down)\n";
  out += "  declination  " + FormatFixed(f.declination_deg, 3) + " deg (positive east)\n";
  out += "  secular variation: north " + Signed(f.secular_variation.north_nT_per_year, 1) +
         ", east " + Signed(f.secular_variation.east_nT_per_year, 1) + ", down " +
         Signed(f.secular_variation.down_nT_per_year, 1) + " nT/year\n";
  return out;
}

}  // namespace

Action AddFieldCommand(CLI::App& app, const GlobalOptions& global) {
  auto options = std::make_shared<FieldOptions>();
  CLI::App* cmd = app.add_subcommand(
      "field", "The geomagnetic field at a site and date, as the service computes it");
  options->site.AddTo(*cmd, /*required=*/true);
  cmd->add_flag("--json", options->json, "Print the service's JSON answer");
  return [options, &global]() {
    const client::Client client = global.MakeClient();
    const wire::FieldAnswer answer = client.Field(options->site.Request());
    WriteOutput("-", options->json ? wire::Dump(wire::ToJson(answer)) + "\n" : Render(answer));
    return ExitCode::kOk;
  };
}

}  // namespace magcal::cli
