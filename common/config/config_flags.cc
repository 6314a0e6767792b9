#include "common/config/config_flags.h"

#include "common/config/config_loader.h"

namespace rqf {

void AddConfigFlags(CLI::App& app, ConfigFlags* flags, bool config_required) {
  CLI::Option* config =
      app.add_option("--config", flags->config_path, "Run config file (Protobuf text format)");
  if (config_required) config->required();
  app.add_option(
         "--set", flags->overrides,
         "Override one config field, path.to.field=value (repeatable; lists as [a,b], messages as {...})")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->type_name("FIELD=VALUE")
      ->default_str("");  // no "=[]" in --help where the app captures every default
}

StatusOr<config::RunConfig> LoadConfigFromFlags(const ConfigFlags& flags) {
  if (flags.config_path.empty()) return InvalidArgumentError("no config file given (--config FILE)");
  return LoadRunConfig(flags.config_path, flags.overrides);
}

}  // namespace rqf
