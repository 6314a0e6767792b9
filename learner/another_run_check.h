// RefuseIfAnotherRunIsLive: a learner's check at its start that no other run is live where it is about to run.
//
// Two runs on one DDS domain and topic prefix each reject the other's samples (another run id), so the second
// one's learner and actors sit at 0 env steps for ever while the first trains (issue 22: 541 rejected batches,
// 10 minutes at episode 0). A learner therefore listens before it writes anything: rqf/control is
// TRANSIENT_LOCAL, so a live learner's control state arrives as soon as its writer is discovered, and learners
// send heartbeats on rqf/status twice a second.
#pragma once

#include <chrono>
#include <string>

#include "common/status.h"
#include "common/transport/participant.h"

namespace rqf {

// Joins `dds` (with a participant of its own, left at return) and listens up to `window` on rqf/control and
// rqf/status. A learner of a run other than `own_run_id` that is live (its control state does not say stop, its
// heartbeat not "stopping") is refused with kInvalidArgument (exit 2), a message naming that run, the domain and
// the prefix; a learner of this run (an earlier process of a resumed run) is no obstacle. A window of 0 checks
// nothing. Errors joining DDS are returned as they come (kInvalidArgument, kNotFound, kInternal).
Status RefuseIfAnotherRunIsLive(const transport::ParticipantOptions& dds, const std::string& own_run_id,
                                std::chrono::milliseconds window);

}  // namespace rqf
