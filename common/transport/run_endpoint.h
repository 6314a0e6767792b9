// Where a running learner can be reached: <run_dir>/dds-endpoint.txt, written by rqf-learner when it joins the
// domain, so that a tool given only the run directory (rqf-ctl --run-dir) joins the same domain and topics even
// when the launcher chose them by flags (rqf-experiment's --dds-domain-base) rather than in the config.
//
// The file: one "key value" line per field, in this order, a value possibly empty:
//   domain_id 60
//   topic_prefix rqfexp0/
//   profile local
//   profiles_dir
//   discovery_server
#pragma once

#include <filesystem>

#include "common/status.h"
#include "common/transport/participant.h"

namespace rqf {

inline constexpr char kRunEndpointFile[] = "dds-endpoint.txt";

// Writes `options` (the participant's, as it joined) atomically to <run_dir>/dds-endpoint.txt.
Status WriteRunEndpoint(const std::filesystem::path& run_dir, const transport::ParticipantOptions& options);
// kNotFound when the run directory has no endpoint file (a learner that never started, or of an older
// version); kDataLoss naming the line when it is malformed.
StatusOr<transport::ParticipantOptions> ReadRunEndpoint(const std::filesystem::path& run_dir);

}  // namespace rqf
