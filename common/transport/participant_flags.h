#pragma once

#include "common/transport/participant.h"

namespace CLI {
class App;
}  // namespace CLI

namespace rqf::transport {

// Where a process takes the DDS domain and topic prefix that no flag gives; --help says it, since the
// ParticipantOptions defaults (0, "rqf/") are not what such a process uses.
enum class DdsFlagDefaults {
  kConfig,  // the config's transport section (rqf-learner, rqf-actor, rqf-launch, rqf-record, rqf-replay)
  kRunDirEndpoint,  // rqf-ctl: the endpoint of --run-dir's learner, else ParticipantOptions' own
};

// Adds the command-line flags every rqf process shares for joining a run's DDS domain, writing into
// *options (which must outlive the parse):
//   --dds-domain N          ParticipantOptions::domain_id (default: see `defaults`)
//   --dds-prefix P          topic_prefix (default: see `defaults`)
//   --dds-profile NAME|XML  profile (default: see `defaults`; $RQF_DDS_PROFILE, else "local", only where
//                           neither a config nor a run endpoint names one)
//   --dds-profiles-dir DIR  profiles_dir
//   --discovery-server IP:PORT  discovery_server (default: $RQF_DISCOVERY_SERVER)
// The values are checked by ParticipantOptions::Validate() when the participant is created.
void AddParticipantFlags(CLI::App* app, ParticipantOptions* options,
                         DdsFlagDefaults defaults = DdsFlagDefaults::kConfig);

// Copies into *options each field of `flags` (filled by AddParticipantFlags on `app`) whose flag was given on
// the command line, so that a flag overrides the config's transport section and an absent one does not.
void OverrideFromGivenFlags(const CLI::App& app, const ParticipantOptions& flags,
                            ParticipantOptions* options);

}  // namespace rqf::transport
