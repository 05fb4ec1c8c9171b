// magcal: the command-line tool of calibration and production stations.
// A thin main: parse, run the chosen subcommand, map failures to one line on
// stderr and a documented exit code.

#include <CLI/CLI.hpp>
#include <iostream>
#include <map>

#include "cli.h"
#include "magcal/common/error.h"
#include "magcal/common/version.h"

namespace {

using magcal::cli::ExitCode;

constexpr const char* kExitCodes =
    "Environment: MAGCAL_SERVER (--server), MAGCAL_KEY (--key), MAGCAL_CACHE_DIR (--cache-dir),\n"
    "MAGCAL_TRUST_FILE (--trust-file), MAGCAL_REQUIRE_SIGNATURE (--require-signature).\n"
    "\n"
    "Exit codes:\n"
    "  0  ok\n"
    "  1  internal error (a bug in magcal; please report it)\n"
    "  2  bad input: command line, unreadable or invalid file, or the server said 400/409/413/422\n"
    "  3  calibration rejected: stored, but it failed a quality gate (see the verdict)\n"
    "  4  server unreachable (and no cached answer to fall back on)\n"
    "  5  authentication: missing or unknown key (401) or a role that may not (403)\n"
    "  6  not found: no such sensor, parameter version or calibration (404)\n"
    "  7  server error: 5xx, or an answer that is malformed or fails its digest\n"
    "  8  untrusted parameter set: its signature fails, names a key the trust file does not\n"
    "     list, or is missing while --require-signature is set (refused, nothing written)\n";

// Failures print exactly one line.
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

int Fail(ExitCode code, const std::string& message) {
  if (!message.empty()) std::cerr << "magcal: error: " << OneLine(message) << '\n';
  return static_cast<int>(code);
}

/// The options every command shares (before or after the command word).
void AddGlobalOptions(CLI::App& app, magcal::cli::GlobalOptions& global) {
  app.add_option("--server", global.server, "Service base URL")
      ->envname("MAGCAL_SERVER")
      ->capture_default_str();
  app.add_option("--key", global.key, "API key (Authorization: Bearer)")->envname("MAGCAL_KEY");
  app.add_option("--timeout", global.timeout_s, "Seconds to wait for each read/write")
      ->capture_default_str();
  app.add_option("--connect-timeout", global.connect_timeout_s, "Seconds to wait for a connection")
      ->capture_default_str();
  app.add_option("--attempts", global.attempts,
                 "Attempts per request (retries reuse the same Idempotency-Key)")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
  app.add_option("--cache-dir", global.cache_dir,
                 "Parameter cache directory (default $MAGCAL_CACHE_DIR, else "
                 "$XDG_CACHE_HOME/magcal, else ~/.cache/magcal)")
      ->envname("MAGCAL_CACHE_DIR");
  app.add_flag("--no-cache", global.no_cache, "Neither read nor write the parameter cache");
  app.add_option("--trust-file", global.trust_file,
                 "The service's signing keys (GET /v1/signing-keys): parameter sets whose "
                 "signature fails or names another key are refused (exit 8)")
      ->envname("MAGCAL_TRUST_FILE");
  app.add_flag("--require-signature", global.require_signature,
               "Refuse unsigned parameter sets too (needs --trust-file)")
      ->envname("MAGCAL_REQUIRE_SIGNATURE");
  app.add_flag("-q,--quiet", global.quiet, "No notes on stderr (warnings and errors still appear)");
}

/// A command line CLI11 refused: the exit code and sentence of a bad input.
int ParseFailure(const CLI::App& app, int argc, char** argv, const CLI::ParseError& e) {
  // CLI11 2.1 reports an unknown command word as a missing subcommand; name it.
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->check_name(argv[1]);
    if (!known) {
      return Fail(ExitCode::kBadInput,
                  "unknown command '" + std::string(argv[1]) + "' (see 'magcal --help')");
    }
  }
  return Fail(ExitCode::kBadInput, std::string(e.what()) + " (see 'magcal --help')");
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = magcal::cli;
  CLI::App app{
      "magcal: submit magnetometer calibrations to the magcal service, fetch and apply their "
      "parameter sets.",
      "magcal"};
  app.footer(kExitCodes);
  app.set_version_flag("--version", magcal::VersionLine("magcal"),
                       "Print the version and source revision and exit");
  app.require_subcommand(1);
  app.fallthrough();

  cli::GlobalOptions global;
  AddGlobalOptions(app, global);

  std::map<const CLI::App*, cli::Action> actions;
  auto add = [&](cli::Action (*register_command)(CLI::App&, const cli::GlobalOptions&)) {
    const std::size_t before = app.get_subcommands({}).size();
    cli::Action action = register_command(app, global);
    const auto subs = app.get_subcommands({});
    if (subs.size() == before + 1) actions[subs.back()] = std::move(action);
  };
  add(cli::AddFieldCommand);
  add(cli::AddSimulateCommand);
  add(cli::AddSubmitCommand);
  add(cli::AddParamsCommand);
  add(cli::AddApplyCommand);
  add(cli::AddSyncCommand);
  add(cli::AddReportCommand);
  add(cli::AddCheckCommand);
  for (CLI::App* sub : app.get_subcommands({})) sub->footer(kExitCodes);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return ParseFailure(app, argc, argv, e);
  }

  try {
    for (const CLI::App* sub : app.get_subcommands()) {
      const auto it = actions.find(sub);
      if (it != actions.end()) return static_cast<int>(it->second());
    }
    return Fail(ExitCode::kBadInput, "no command given (see 'magcal --help')");
  } catch (const cli::Exit& e) {
    return Fail(e.code(), e.what());
  } catch (const magcal::client::ClientError& e) {
    return Fail(magcal::client::ExitCodeOf(e.kind()), e.what());
  } catch (const magcal::Error& e) {
    const bool internal = e.kind() == magcal::ErrorKind::kInternal;
    std::string message = e.what();
    if (!e.pointer().empty() && message.find(e.pointer()) == std::string::npos) {
      message += " (at " + e.pointer() + ")";
    }
    return Fail(internal ? ExitCode::kInternal : ExitCode::kBadInput, message);
  } catch (const std::exception& e) {
    return Fail(ExitCode::kInternal, std::string("unexpected failure: ") + e.what());
  }
}
