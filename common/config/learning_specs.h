// The learning core's specs (common/learning/q_functional.h, common/learning/action_maximizer.h) read from a run config, so
// that the learner and the actors build their networks and maximisers the same way.
#pragma once

#include "common/learning/action_maximizer.h"
#include "common/learning/q_functional.h"
#include "idl/config.pb.h"

namespace rqf {

// The coefficient network and basis of every agent. REQUIRES: a resolved, validated config.
QFunctionalSpec QFunctionalSpecFromConfig(const config::RunConfig& config, int observation_dim, int action_dim);

// How max_a Q is found (random search with its sample count, or the exact quadratic maximum).
MaximizerSpec MaximizerSpecFromConfig(const config::RunConfig& config);

}  // namespace rqf
