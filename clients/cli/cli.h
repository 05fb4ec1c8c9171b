#pragma once
// Shared plumbing of the `magcal` subcommands: the global options, the client
// they configure, the one-line failure convention and small I/O helpers.

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/client/client.h"
#include "magcal/common/number_format.h"  // every subcommand prints numbers

namespace magcal::cli {

using client::ExitCode;

/// Options every subcommand understands (given before or after it).
struct GlobalOptions {
  std::string server = "http://127.0.0.1:8080";
  std::string key;
  double timeout_s = 60.0;
  double connect_timeout_s = 3.0;
  int attempts = 3;
  std::string cache_dir;
  bool no_cache = false;
  bool quiet = false;
  std::string trust_file;
  bool require_signature = false;

  /// The client options these describe (BadInput for unusable timeouts).
  [[nodiscard]] client::ClientOptions Options() const;
  /// The client these options describe.
  [[nodiscard]] client::Client MakeClient() const;
};

/// Ends a command with an exit code and one line on stderr (empty: no line).
class Exit : public std::runtime_error {
 public:
  Exit(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  [[nodiscard]] ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

/// A bad-input failure (exit 2) with a sentence.
[[noreturn]] void BadInput(const std::string& message);

/// One registered subcommand: what it runs once parsed.
using Action = std::function<ExitCode()>;

/// Registration functions, one per subcommand (cmd_*.cc). Each adds its
/// subcommand to `app` and returns what to run when it was chosen.
Action AddFieldCommand(CLI::App& app, const GlobalOptions& global);
Action AddSimulateCommand(CLI::App& app, const GlobalOptions& global);
Action AddSubmitCommand(CLI::App& app, const GlobalOptions& global);
Action AddParamsCommand(CLI::App& app, const GlobalOptions& global);
Action AddApplyCommand(CLI::App& app, const GlobalOptions& global);
Action AddSyncCommand(CLI::App& app, const GlobalOptions& global);
Action AddReportCommand(CLI::App& app, const GlobalOptions& global);
Action AddCheckCommand(CLI::App& app, const GlobalOptions& global);

/// The whole contents of a file ("-" = stdin); BadInput naming it when unreadable.
std::string ReadInput(const std::string& path);
/// Writes `text` to `path` ("-" or empty = stdout), atomically for files.
void WriteOutput(const std::string& path, const std::string& text);

/// A note on stderr ("magcal: ..."), unless --quiet.
void Note(const GlobalOptions& global, const std::string& message);
/// A warning on stderr, always.
void Warn(const std::string& message);

/// Parses "a,b,c" into three finite numbers; BadInput naming `flag` otherwise.
Eigen::Vector3d ParseTriple(const std::string& text, const std::string& flag);

/// Site options shared by field, simulate, submit and apply.
struct SiteOptions {
  std::optional<double> latitude_deg;
  std::optional<double> longitude_deg;
  double altitude_m = 0.0;
  std::string date;
  std::string model{GeomagModelName(kDefaultGeomagModel)};

  /// Adds --latitude, --longitude, --altitude, --date, --model to `app`.
  void AddTo(CLI::App& app, bool required);
  [[nodiscard]] bool given() const { return latitude_deg.has_value(); }
  /// The request for GET /v1/field; BadInput when a part is missing.
  [[nodiscard]] client::FieldRequest Request() const;
};

/// The choices of an option's check, read from a table of wire names (kMethodNames
/// through MethodWireNames, kGeomagModelNames, kYawZeroNames, wire::kOutputUnits), so
/// the CLI accepts exactly what the server does.
std::vector<std::string> Choices(std::span<const std::string_view> names);

/// Adds --yaw-zero to `app`.
void AddYawZeroOption(CLI::App& app, std::string& yaw_zero);
/// "magnetic_north" | "geographic_north" -> YawZero (checked by the option).
YawZero ParseYawZeroFlag(const std::string& text);

}  // namespace magcal::cli
