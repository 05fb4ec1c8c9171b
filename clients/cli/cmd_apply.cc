// magcal apply --params FILE: compensate a raw CSV stream, stdin -> stdout.
//
// Input: a header row naming at least vx,vy,vz (raw output in the set's unit)
// and optionally yaw_deg,pitch_deg,roll_deg; other columns pass through.
// Output: every input column, then bx_nT,by_nT,bz_nT (B_body = matrix⁻¹(V −
// offset)) and, when yaw_deg and pitch_deg are present, roll_deg_measured
// (docs/spec/model.md §9, from the compensated Y/Z and the site field).
// A thermal set (one with a temperature block, model.md §18) is applied at each row's
// temperature, read from --temperature-column NAME; outside its calibrated range a row is
// refused (exit 2, naming the row, the column and the range) unless --clamp-temperature
// says to use the nearest edge (a warning on stderr). A set without the block is applied
// exactly as before: the temperature column is then not read, the output is the same bytes.

#include <charconv>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <vector>

#include "cli.h"
#include "magcal/calib/metrics.h"
#include "magcal/common/angles.h"
#include "magcal/wire/signature.h"

namespace magcal::cli {
namespace {

struct ApplyOptions {
  std::string params;
  std::string input = "-";
  std::string output = "-";
  std::string field_ned;
  std::string field_fid;
  SiteOptions site;
  std::string yaw_zero = "magnetic_north";
  bool summary = false;
  std::string temperature_column;
  bool clamp_temperature = false;
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find(',', start);
    std::string cell = line.substr(start, end == std::string::npos ? end : end - start);
    if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') {
      cell = cell.substr(1, cell.size() - 2);
    }
    cells.push_back(std::move(cell));
    if (end == std::string::npos) return cells;
    start = end + 1;
  }
}

/// The set of a file of 'magcal params' or 'magcal sync', its digest and its signature
/// checked (the signature by the station's trust policy, as the client library does).
wire::ParameterSet LoadParameters(const std::string& path, const GlobalOptions& global) {
  const std::string text = ReadInput(path);
  wire::ParameterSet set;
  wire::SignedDocument signed_doc;
  try {
    signed_doc = wire::SplitSigned(nlohmann::json::parse(text));
    set = wire::ParseParameterSet(signed_doc.document);
  } catch (const std::exception& e) {
    BadInput(path + " is not a parameter set (the JSON of 'magcal params'): " + e.what());
  }
  if (!wire::VerifyParameterDigest(set)) {
    BadInput(path + " fails its digest (it says " + set.digest + ", its content gives " +
             wire::ParameterDigest(set) + "): the file was edited or damaged");
  }
  (void)client::TrustPolicy::FromOptions(global.Options())
      .Check(signed_doc.document, signed_doc.signature_text, "the parameter set in " + path);
  return set;
}

std::optional<ReferenceField> SiteFieldFromFlags(const ApplyOptions& o,
                                                 const GlobalOptions& global) {
  const int given =
      (o.field_ned.empty() ? 0 : 1) + (o.field_fid.empty() ? 0 : 1) + (o.site.given() ? 1 : 0);
  if (given > 1) BadInput("give the site field once: --field-ned, --field-fid or the site flags");
  // Explicit fields are used as given: north is where yaw 0 points.
  if (!o.field_ned.empty()) {
    const Eigen::Vector3d ned = ParseTriple(o.field_ned, "--field-ned");
    return ReferenceField::FromNed(ned(0), ned(1), ned(2));
  }
  if (!o.field_fid.empty()) {
    const Eigen::Vector3d fid = ParseTriple(o.field_fid, "--field-fid");
    if (!(fid(0) > 0.0)) BadInput("--field-fid: the total intensity must be positive");
    return ReferenceField::FromFid(fid(0), fid(1), fid(2));
  }
  if (o.site.given()) {
    return client::SiteField(global.MakeClient().Field(o.site.Request()),
                             ParseYawZeroFlag(o.yaw_zero));
  }
  return std::nullopt;
}

double ParseCell(const std::vector<std::string>& cells, int column, const std::string& name,
                 std::size_t line_number) {
  const std::string& cell = cells[static_cast<std::size_t>(column)];
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
  if (cell.empty() || ec != std::errc() || ptr != cell.data() + cell.size() ||
      !std::isfinite(value)) {
    BadInput("input line " + std::to_string(line_number) + ": " + name + " \"" + cell +
             "\" is not a finite number");
  }
  return value;
}

/// The input's header line and where its columns are.
struct InputColumns {
  std::string header_line;
  std::vector<std::string> names;
  int vx = -1, vy = -1, vz = -1;
  int yaw = -1, pitch = -1, roll = -1;
  bool attitude = false;  ///< yaw_deg and pitch_deg present: roll is computed
  int temperature = -1;   ///< the --temperature-column of a thermal set, else -1
  std::string temperature_name;
};

/// Reads up to the first non-blank line, the CSV header, and finds its columns.
InputColumns ReadHeader(std::istream& in, std::size_t& line_number,
                        const std::string& temperature_name) {
  InputColumns c;
  std::string line;
  while (c.names.empty() && std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") != std::string::npos) c.names = SplitCsv(line);
  }
  if (c.names.empty()) BadInput("the input is empty: expected a CSV header with vx,vy,vz");
  c.header_line = line;
  auto column = [&c](const std::string& name) {
    for (std::size_t i = 0; i < c.names.size(); ++i) {
      if (c.names[i] == name) return static_cast<int>(i);
    }
    return -1;
  };
  c.vx = column("vx"), c.vy = column("vy"), c.vz = column("vz");
  if (c.vx < 0 || c.vy < 0 || c.vz < 0) {
    BadInput("the input header \"" + line + "\" lacks vx, vy or vz");
  }
  c.yaw = column("yaw_deg"), c.pitch = column("pitch_deg"), c.roll = column("roll_deg");
  c.attitude = c.yaw >= 0 && c.pitch >= 0;
  if (!temperature_name.empty()) {
    c.temperature = column(temperature_name);
    c.temperature_name = temperature_name;
    if (c.temperature < 0) {
      BadInput("the input header \"" + line + "\" has no column \"" + temperature_name +
               "\" (--temperature-column)");
    }
  }
  return c;
}

/// What applying the parameters to the rows gave, for the summary line.
struct ApplyTotals {
  std::size_t rows = 0;
  calib::ErrorAccumulator field_error, roll_error;
  std::size_t clamped = 0;  ///< rows of a thermal set applied at a range edge
};

/// B_body of one row: at the row's temperature for a thermal set (c.temperature ≥ 0).
Eigen::Vector3d FieldOfRow(const std::vector<std::string>& cells, const InputColumns& c,
                           std::size_t line_number, const client::Compensator& compensator,
                           calib::OutsideRange outside, ApplyTotals& t) {
  const Eigen::Vector3d v(ParseCell(cells, c.vx, "vx", line_number),
                          ParseCell(cells, c.vy, "vy", line_number),
                          ParseCell(cells, c.vz, "vz", line_number));
  if (c.temperature < 0) return compensator.FieldBody_nT(v);
  const double temperature_C = ParseCell(cells, c.temperature, c.temperature_name, line_number);
  try {
    const client::Compensator::Applied a = compensator.Apply(v, temperature_C, outside);
    if (a.clamped && t.clamped++ == 0) {
      std::cerr << "magcal: warning: input line " << line_number << ", column "
                << c.temperature_name << ": " << a.warning << '\n';
    }
    return a.field_nT;
  } catch (const client::ClientError& e) {
    BadInput("input line " + std::to_string(line_number) + ", column " + c.temperature_name + ": " +
             e.what());
  }
}

/// Writes every data row with its compensated field (and measured roll) appended.
ApplyTotals ApplyRows(std::istream& in, std::ostream& out, const InputColumns& c,
                      std::size_t line_number, const client::Compensator& compensator,
                      const std::optional<ReferenceField>& site, calib::OutsideRange outside) {
  ApplyTotals t;
  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != c.names.size()) {
      BadInput("input line " + std::to_string(line_number) + " has " +
               std::to_string(cells.size()) + " columns, the header " +
               std::to_string(c.names.size()));
    }
    const Eigen::Vector3d b = FieldOfRow(cells, c, line_number, compensator, outside, t);
    out << line << ',' << FormatShortest(b(0)) << ',' << FormatShortest(b(1)) << ','
        << FormatShortest(b(2));
    if (site) t.field_error.Add(b.norm() - site->total_nT());
    if (c.attitude) {
      const double roll_deg =
          client::Compensator::RollDeg(b, ParseCell(cells, c.yaw, "yaw_deg", line_number),
                                       ParseCell(cells, c.pitch, "pitch_deg", line_number), *site);
      out << ',' << FormatShortest(roll_deg);
      if (c.roll >= 0) {
        const double true_roll_deg = ParseCell(cells, c.roll, "roll_deg", line_number);
        t.roll_error.Add(RadToDeg(WrapPi(DegToRad(roll_deg) - DegToRad(true_roll_deg))));
      }
    }
    out << '\n';
    ++t.rows;
  }
  return t;
}

void PrintSummary(const wire::ParameterSet& set, const ApplyTotals& t,
                  const std::optional<ReferenceField>& site) {
  std::string text = "applied " + set.serial + " version " + std::to_string(set.version) + " to " +
                     std::to_string(t.rows) + " rows";
  if (site) {
    const calib::ErrorStats f = t.field_error.Stats();
    text += "; |B|-F (F = " + FormatFixed(site->total_nT(), 1) + " nT): rms " +
            FormatFixed(f.rms, 3) + " max " + FormatFixed(f.max, 3) + " nT";
  }
  if (t.roll_error.Stats().count > 0) {
    const calib::ErrorStats r = t.roll_error.Stats();
    text += "; roll error: rms " + FormatFixed(r.rms, 4) + " max " + FormatFixed(r.max, 4) + " deg";
  }
  if (t.clamped > 0) text += "; " + std::to_string(t.clamped) + " rows clamped to the range";
  std::cerr << "magcal: " << text << '\n';
}

ExitCode Run(const ApplyOptions& o, const GlobalOptions& global) {
  const wire::ParameterSet set = LoadParameters(o.params, global);
  const client::Compensator compensator(set);
  const std::optional<ReferenceField> site = SiteFieldFromFlags(o, global);

  std::ifstream file;
  if (o.input != "-") {
    file.open(o.input);
    if (!file) BadInput("cannot open " + o.input);
  }
  std::istream& in = o.input == "-" ? std::cin : file;
  std::ofstream out_file;
  if (o.output != "-") {
    out_file.open(o.output, std::ios::trunc);
    if (!out_file) BadInput("cannot write " + o.output);
  }
  std::ostream& out = o.output == "-" ? std::cout : out_file;

  // The temperature column is read only for a thermal set; for any other the output stays
  // byte for byte what it was without the flag.
  if (compensator.thermal() && o.temperature_column.empty()) {
    BadInput(o.params +
             " is a thermal parameter set: give --temperature-column NAME, the "
             "input column of the sensor's temperature in °C");
  }
  if (!compensator.thermal() && !o.temperature_column.empty()) {
    std::cerr << "magcal: note: " << o.params << " has no temperature block; --temperature-column "
              << o.temperature_column << " is not used\n";
  }
  std::size_t line_number = 0;
  const InputColumns columns =
      ReadHeader(in, line_number, compensator.thermal() ? o.temperature_column : "");
  if (columns.attitude && !site) {
    BadInput(
        "the input has yaw_deg and pitch_deg, so roll needs the site field: give "
        "--field-ned, --field-fid or --latitude/--longitude/--date");
  }
  out << columns.header_line << ",bx_nT,by_nT,bz_nT"
      << (columns.attitude ? ",roll_deg_measured" : "") << '\n';
  const ApplyTotals totals =
      ApplyRows(in, out, columns, line_number, compensator, site,
                o.clamp_temperature ? calib::OutsideRange::kClamp : calib::OutsideRange::kRefuse);
  if (totals.clamped > 1) {
    std::cerr << "magcal: warning: " << totals.clamped
              << " rows were outside the thermal model's range and clamped to its edge\n";
  }
  out.flush();
  if (!out) throw Exit(ExitCode::kBadInput, "cannot write the output");
  if (o.summary) PrintSummary(set, totals, site);
  return ExitCode::kOk;
}

}  // namespace

Action AddApplyCommand(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ApplyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "apply",
      "Compensate a raw CSV stream (stdin -> stdout) with a parameter set: adds "
      "bx_nT,by_nT,bz_nT and, when yaw_deg,pitch_deg are present, roll_deg_measured");
  cmd->add_option("--params", o->params, "Parameter set file (JSON from 'magcal params')")
      ->required();
  cmd->add_option("-i,--input", o->input, "Input CSV ('-' = stdin)")->capture_default_str();
  cmd->add_option("-o,--output", o->output, "Output CSV ('-' = stdout)")->capture_default_str();
  cmd->add_option("--field-ned", o->field_ned,
                  "Site field N,E,D in nT (north = where yaw 0 points), for roll");
  cmd->add_option("--field-fid", o->field_fid,
                  "Site field as total nT, inclination deg, declination deg, for roll");
  o->site.AddTo(*cmd, /*required=*/false);
  AddYawZeroOption(*cmd, o->yaw_zero);
  cmd->add_option("--temperature-column", o->temperature_column,
                  "Input column of the sensor temperature (°C), for a thermal parameter set");
  cmd->add_flag("--clamp-temperature", o->clamp_temperature,
                "Outside a thermal set's range use its nearest edge (with a warning) instead "
                "of refusing the row");
  cmd->add_flag("--summary", o->summary,
                "Print |B|-F and, with roll_deg, the roll error (rms, max) on stderr");
  return [o, &global]() { return Run(*o, global); };
}

}  // namespace magcal::cli
