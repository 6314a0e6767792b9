// K Ant environments in one process, sharing one read-only AntModel (K mjData, one mjModel).
//
// Data flow: K joint actions -> each AntEnv::Step in turn (one thread) -> K StepResults; an environment whose
// episode ended is reset at once, so `observations` always holds what the policy should act on next.
// Env k is seeded with base seed + k (EnvPool's rule), so a VectorEnv of one equals a single AntEnv.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "actor/ant_env.h"

namespace rqf {

struct VectorStep {
  std::vector<StepResult> results;  // (K), the transition of each env; results[k].observations = s'
  std::vector<JointObservation>
      observations;  // (K), s to act on next: s' or, after an episode end, the new s_0
};

class VectorEnv {
 public:
  // Throws std::invalid_argument if num_envs < 1 or the config is bad.
  VectorEnv(std::shared_ptr<const AntModel> model, const AntEnvConfig& config, int num_envs);

  int size() const { return static_cast<int>(envs_.size()); }
  AntEnv& env(int k) { return *envs_.at(k); }
  const AntEnv& env(int k) const { return *envs_.at(k); }

  // Resets every env (env k reseeded with base seed + k); returns the K initial observations.
  std::vector<JointObservation> ResetAll();
  // Steps every env with its action (REQUIRES: actions.size() == size(), else std::invalid_argument) and
  // resets the ones whose episode ended.
  VectorStep StepAll(std::span<const JointAction> actions);

  // Applies the same malfunction to `agent` in every env.
  void SetMalfunction(int agent, const MalfunctionSpec& spec);
  // Sums of the envs' stats.
  AntEnvStats stats() const;

 private:
  std::vector<std::unique_ptr<AntEnv>> envs_;
  std::uint64_t base_seed_;
};

}  // namespace rqf
