// The command line, as every rqf program parses it: CLI11's own --help and error messages, and the project's
// exit codes -- 0 after --help (or --version), 2 for a usage error (an unknown option, a value a check refuses,
// a misspelt --log-level: log_level_flag.h).
#pragma once

#include <optional>

#include <CLI/CLI.hpp>

namespace rqf {

// Parses argv into `app`'s options. nullopt: go on and run; else the exit code main() returns at once (the help
// or the error has been printed).
inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

}  // namespace rqf
