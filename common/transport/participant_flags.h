#pragma once

#include "common/transport/participant.h"

namespace CLI {
class App;
}  // namespace CLI

namespace rqf::transport {

// Adds the command-line flags every rqf process shares for joining a run's DDS domain, writing into
// *options (which must outlive the parse):
//   --dds-domain N          ParticipantOptions::domain_id
//   --dds-prefix P          topic_prefix (default "rqf/")
//   --dds-profile NAME|XML  profile (default: $RQF_DDS_PROFILE, else "local")
//   --dds-profiles-dir DIR  profiles_dir
//   --discovery-server IP:PORT  discovery_server (default: $RQF_DISCOVERY_SERVER)
// The values are checked by ParticipantOptions::Validate() when the participant is created.
void AddParticipantFlags(CLI::App* app, ParticipantOptions* options);

// Copies into *options each field of `flags` (filled by AddParticipantFlags on `app`) whose flag was given on
// the command line, so that a flag overrides the config's transport section and an absent one does not.
void OverrideFromGivenFlags(const CLI::App& app, const ParticipantOptions& flags, ParticipantOptions* options);

}  // namespace rqf::transport
