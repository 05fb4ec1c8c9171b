// magcal check SERIAL FILE [--product]: run an acceptance check from a station (docs/spec/api.md
// §11.4): post 6–24 fixture poses (a JSON body of docs/spec/api.md, or CSV with the site flags)
// to be compensated with the sensor's current (or a pinned) set, or the product's effective
// set, and print the verdict figure by figure; exit 3 when the check failed (it is stored
// "as found" either way).

#include <memory>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "magcal/common/error.h"
#include "magcal/wire/calibration_request.h"

namespace magcal::cli {
namespace {

struct CheckOptions {
  std::string serial;
  std::string file;
  bool product = false;
  std::optional<long long> version;
  SiteOptions site;
  std::string yaw_zero{ToString(YawZero::kMagneticNorth)};
  std::optional<double> angle_std_deg, total_std_nT, inclination_std_deg, declination_std_deg;
  bool json = false;
};

wire::QueryParams CheckQuery(const CheckOptions& o) {
  wire::QueryParams q;
  if (o.version) q.emplace("version", std::to_string(*o.version));
  const auto add = [&q](const char* name, const std::optional<double>& v) {
    if (v) q.emplace(name, FormatShortest(*v));
  };
  add("fixture_angle_std_deg", o.angle_std_deg);
  add("fixture_total_std_nT", o.total_std_nT);
  add("fixture_inclination_std_deg", o.inclination_std_deg);
  add("fixture_declination_std_deg", o.declination_std_deg);
  return q;
}

client::Submission SubmissionOf(const CheckOptions& o, const std::string& body) {
  const std::size_t first = body.find_first_not_of(" \t\r\n");
  const bool json = o.file.ends_with(".json") ||
                    (!o.file.ends_with(".csv") && first != std::string::npos && body[first] == '{');
  try {
    if (json) {
      (void)wire::ParseCalibrationJson(body);  // a bad file is reported offline
      return client::Submission::Json(body);
    }
    const client::FieldRequest site = o.site.Request();
    wire::QueryParams q{{"latitude_deg", FormatShortest(site.latitude_deg)},
                        {"longitude_deg", FormatShortest(site.longitude_deg)},
                        {"altitude_m", FormatShortest(site.altitude_m)},
                        {"date", site.date},
                        {"model", site.model},
                        {"yaw_zero", o.yaw_zero}};
    (void)wire::ParseCalibrationCsv(body, q);
    return client::Submission::Csv(body, q);
  } catch (const Error& e) {
    BadInput((o.file == "-" ? std::string("standard input") : o.file) + ": " + e.what());
  }
}

std::string Verdict(const client::CheckResult& r) {
  const nlohmann::json doc = nlohmann::json::parse(r.body);
  std::string out = std::string(r.passed ? "PASSED" : "FAILED") + ": acceptance check " +
                    doc.value("id", "") + " of " + doc.value("subject", "") + " " +
                    doc.value("serial", "") + ", set version " +
                    std::to_string(doc["set"].value("version", 0)) + ", " +
                    std::to_string(doc["poses"].size()) + " poses (stored as found)\n";
  for (const auto& f : doc["figures"]) {
    std::string name = f.value("name", "");
    name.resize(14, ' ');
    const std::string unit = f.value("unit", "");
    out += std::string("  ") + (f.value("passed", false) ? "pass" : "FAIL") + " " + name + " rms " +
           FormatSignificant(f.value("rms", 0.0), 4) + " " + unit + "  max " +
           FormatSignificant(f.value("max_abs", 0.0), 4) + " " + unit + "  U " +
           FormatSignificant(f.value("uncertainty", 0.0), 4) + " " + unit + "  En " +
           FormatFixed(f.value("en", 0.0), 2) + "\n";
  }
  for (const std::string& reason : r.reasons) out += "  reason: " + reason + "\n";
  return out;
}

ExitCode Run(const CheckOptions& o, const GlobalOptions& global) {
  client::CheckSerial(o.serial);
  const client::Submission submission = SubmissionOf(o, ReadInput(o.file));
  const client::CheckResult result = global.MakeClient().SubmitCheck(
      o.product ? client::SetOwner::kProduct : client::SetOwner::kSensor, o.serial, submission,
      CheckQuery(o));
  WriteOutput("-", o.json ? result.body + "\n" : Verdict(result));
  return result.passed ? ExitCode::kOk : ExitCode::kRejected;
}

}  // namespace

Action AddCheckCommand(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<CheckOptions>();
  CLI::App* cmd = app.add_subcommand(
      "check",
      "Run an acceptance check: post 6-24 fixture poses, compensated with the sensor's (or the "
      "product's) set, and print the verdict; exit 3 when it failed");
  cmd->add_option("SERIAL", o->serial, "Sensor serial number (a product's with --product)")
      ->required();
  cmd->add_option("FILE", o->file,
                  "The poses: .json (docs/spec/api.md body, one segment per pose) or .csv "
                  "('-' = stdin)")
      ->required();
  cmd->add_flag("--product", o->product, "SERIAL is a product's: check its effective set");
  cmd->add_option("--version", o->version, "Check this set version instead of the current one")
      ->check(CLI::PositiveNumber);
  o->site.AddTo(*cmd, /*required=*/false);
  AddYawZeroOption(*cmd, o->yaw_zero);
  cmd->add_option("--fixture-angle-std-deg", o->angle_std_deg,
                  "The fixture's per-pose setting error, 1 sigma, degrees")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--fixture-total-std-nT", o->total_std_nT, "The site's F, 1 sigma, nT")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--fixture-inclination-std-deg", o->inclination_std_deg,
                  "The site's I, 1 sigma, degrees")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--fixture-declination-std-deg", o->declination_std_deg,
                  "The site's D (the fixture's heading zero), 1 sigma, degrees")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", o->json, "Print the service's JSON answer instead of the verdict");
  return [o, &global]() { return Run(*o, global); };
}

}  // namespace magcal::cli
