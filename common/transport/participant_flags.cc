#include "common/transport/participant_flags.h"

#include <CLI/CLI.hpp>

#include <string>

namespace rqf::transport {

void AddParticipantFlags(CLI::App* app, ParticipantOptions* options, DdsFlagDefaults defaults) {
  // The default is said in words: CLI11's "=0" would be the struct's value, not the one that applies.
  const bool from_config = defaults == DdsFlagDefaults::kConfig;
  const std::string domain_default =
      from_config ? "the config's transport.domain_id"
                  : "the domain of --run-dir's learner, else " + std::to_string(options->domain_id);
  const std::string prefix_default = from_config
                                         ? "the config's transport.topic_prefix"
                                         : "the prefix of --run-dir's learner, else " + options->topic_prefix;
  app->add_option(
      "--dds-domain", options->domain_id,
      "DDS domain id (0..232); runs in different domains never meet (default: " + domain_default + ")");
  app->add_option("--dds-prefix", options->topic_prefix,
                  "Prefix of every topic name, e.g. rqf/ -> rqf/params (default: " + prefix_default + ")");
  // With a config its transport.profile applies (local unless it says multihost): $RQF_DDS_PROFILE is read
  // only where no config or run endpoint names a profile.
  const std::string profile_default =
      from_config ? "the config's transport.profile"
                  : "the profile of --run-dir's learner, else $RQF_DDS_PROFILE, else local";
  app->add_option("--dds-profile", options->profile,
                  "Transport profile: local, multihost, builtin or an XML file (default: " + profile_default + ")");
  app->add_option("--dds-profiles-dir", options->profiles_dir,
                  "Folder of the named profiles (default $RQF_DDS_PROFILES_DIR, else deploy/profiles)");
  app->add_option("--discovery-server", options->discovery_server,
                  "IP:port of a Fast DDS discovery server to join (default $RQF_DISCOVERY_SERVER)");
}

void OverrideFromGivenFlags(const CLI::App& app, const ParticipantOptions& flags,
                            ParticipantOptions* options) {
  if (app.count("--dds-domain") > 0) options->domain_id = flags.domain_id;
  if (app.count("--dds-prefix") > 0) options->topic_prefix = flags.topic_prefix;
  if (app.count("--dds-profile") > 0) options->profile = flags.profile;
  if (app.count("--dds-profiles-dir") > 0) options->profiles_dir = flags.profiles_dir;
  if (app.count("--discovery-server") > 0) options->discovery_server = flags.discovery_server;
}

}  // namespace rqf::transport
