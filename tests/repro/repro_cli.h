#pragma once
// The command line of the reproduction programs: CLI11, as in server/ and the
// magcal CLI. The options all three share and the one way they parse (--help
// prints and exits 0; an unknown option or a bad value prints CLI11's message
// and exits with its non-zero code).

#include <CLI/CLI.hpp>
#include <string>

namespace repro {

/// --samples-per-turn N, at least `min` (the protocol's resolution per turn).
inline CLI::Option* AddSamplesPerTurn(CLI::App& app, int& value, int min) {
  return app.add_option("--samples-per-turn", value, "Samples per turntable turn")
      ->check(CLI::Range(min, 1000000))
      ->capture_default_str();
}

/// --check: assert the figures the documentation states (exit 1 if one is off).
inline CLI::Option* AddCheck(CLI::App& app, bool& check, const std::string& what) {
  return app.add_flag("--check", check, "Exit 1 unless " + what);
}

/// Parses argv into the options of `app`; returns the exit code when the
/// program must stop here (after --help or an error), -1 to go on.
inline int Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return -1;
}

}  // namespace repro
