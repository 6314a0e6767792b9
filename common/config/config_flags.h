// The command-line flags every rqf process reads its config from, so that rqf-learner, rqf-actor and
// rqf-launch spell them alike:
//   --config FILE              the RunConfig text file (configs/*.textproto, or a run's config.textproto)
//   --set path.to.field=VALUE  an override of one field; repeatable, applied in order (config_override.h)
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/status.h"
#include "idl/config.pb.h"

namespace rqf {

struct ConfigFlags {
  std::string config_path;
  std::vector<std::string> overrides;  // in command-line order
};

// Registers --config (required unless `config_required` is false) and --set on `app`, writing into `flags`
// (which must outlive parsing).
void AddConfigFlags(CLI::App& app, ConfigFlags* flags, bool config_required = true);

// LoadRunConfig(flags.config_path, flags.overrides): the resolved, validated config.
StatusOr<config::RunConfig> LoadConfigFromFlags(const ConfigFlags& flags);

}  // namespace rqf
