// --log-level, as every rqf program takes it: one of spdlog's level names, checked at parse time, so that a
// misspelt level is a usage error (exit 2) and not spdlog::level::from_str's silent "off".
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace rqf {

inline CLI::Option* AddLogLevelFlag(CLI::App& app, std::string* level,
                                    const std::string& what = "trace, debug, info, warn, error, critical or off") {
  return app.add_option("--log-level", *level, what)
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
}

}  // namespace rqf
