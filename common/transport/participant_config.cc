#include "common/transport/participant_config.h"

namespace rqf {

transport::ParticipantOptions ParticipantOptionsFromConfig(const config::TransportConfig& transport,
                                                           const std::string& name) {
  transport::ParticipantOptions options;
  options.name = name;
  options.domain_id = transport.domain_id();
  options.topic_prefix = transport.topic_prefix() + "/";
  options.profile = transport.profile() == config::TransportConfig::MULTIHOST ? "multihost" : "local";
  if (transport.has_discovery_server()) options.discovery_server = transport.discovery_server();
  return options;
}

}  // namespace rqf
