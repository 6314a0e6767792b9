// The probe of an export: real observations from the checkpoint's own environment, with what the C++ policy
// computes on each, so that a second runtime can be checked against it (tests/tools/export/export_test.py).
//
// The checkpoint's policy acts in the run's Ant environment (actor/ant_env.h, the config's env section) as a
// train actor would, epsilon-greedy with its Gaussian noise, so that the states are the ones training visits.
// Every env step gives one row per agent:
//   agent, obs_0 .. obs_41, coef_0 .. coef_{K-1} (the agent's coefficient network, float32 as the actors
//   compute it), and with a polynomial basis of order 2: greedy_0, greedy_1 (the exact maximiser's action,
//   common/learning/action_maximizer.h) and greedy_q (its value).
#pragma once

#include <cstdint>
#include <filesystem>

#include "common/status.h"
#include "idl/checkpoint.pb.h"

namespace rqf {

struct ProbeOptions {
  int64_t steps = 1000;   // env steps; rows = steps x agents
  double epsilon = 0.2;   // of the acting policy that visits the states
  uint64_t seed = 1;      // of the environment and the exploration
};

// Writes the probe CSV to `path` atomically. kInvalidArgument when the checkpoint does not fit its config.
Status WritePolicyProbe(const checkpoint::Checkpoint& checkpoint, const ProbeOptions& options,
                        const std::filesystem::path& path);

}  // namespace rqf
