// LoadActingPolicy: the acting policy a checkpoint holds -- its config's Q-functional and action maximiser for
// the Ant's four agents, with the checkpoint's prediction networks -- for the tools that act from a checkpoint
// (rqf-render, rqf-value-probe, rqf-detect-eval, rqf-export's probe file). The learner's own checkpoints and
// the phase policy files (learner/learner_checkpoint.h) both hold one.
#pragma once

#include <memory>

#include "actor/acting_policy.h"
#include "common/status.h"
#include "idl/checkpoint.pb.h"

namespace rqf {

// kInvalidArgument if the checkpoint does not hold the Ant's four agents, or an agent's weights do not fit its
// config's network (naming the agent).
StatusOr<std::unique_ptr<ActingPolicy>> LoadActingPolicy(const checkpoint::Checkpoint& checkpoint);

}  // namespace rqf
