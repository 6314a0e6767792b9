// The 4x2 partition of the Ant: sizes shared by the environment, the policy and the transport.
#pragma once

#include <array>

namespace rqf {

// Agent i drives leg i + 1 (its hip and its ankle).
inline constexpr int kNumAgents = 4;
// Per-agent action: [hip, ankle] in [-1, 1] each.
inline constexpr int kActionDim = 2;
// Per-agent observation size; the layout is documented in actor/ant_env.h (ObsIndex).
inline constexpr int kObsDim = 42;

// One agent's action: [0] = hip, [1] = ankle, each in [-1, 1].
using AgentAction = std::array<float, kActionDim>;
// All agents' actions at one time step, indexed by agent.
using JointAction = std::array<AgentAction, kNumAgents>;
// One agent's observation (kObsDim values, float32 as the networks use them).
using AgentObservation = std::array<float, kObsDim>;
// All agents' observations at one time step, indexed by agent.
using JointObservation = std::array<AgentObservation, kNumAgents>;

}  // namespace rqf
