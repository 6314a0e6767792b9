// The DDS participant options of a run, as its config's `transport` section gives them, so that the
// learner and every actor of one config join the same domain and topics.
#pragma once

#include <string>

#include "common/transport/participant.h"
#include "idl/config.pb.h"

namespace rqf {

// domain_id from transport.domain_id; topic_prefix "<transport.topic_prefix>/" (the config names the
// prefix without its separator: "rqf_smoke" gives "rqf_smoke/params"); profile "local" or "multihost";
// discovery_server if set. `name` is the participant's name shown by DDS tools.
transport::ParticipantOptions ParticipantOptionsFromConfig(const config::TransportConfig& transport,
                                                           const std::string& name);

}  // namespace rqf
