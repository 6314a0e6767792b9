#include "actor/vector_env.h"

#include <stdexcept>
#include <string>

namespace rqf {

VectorEnv::VectorEnv(std::shared_ptr<const AntModel> model, const AntEnvConfig& config, int num_envs)
    : base_seed_(config.seed) {
  if (num_envs < 1)
    throw std::invalid_argument("VectorEnv: num_envs must be >= 1, got " + std::to_string(num_envs));
  envs_.reserve(num_envs);
  for (int k = 0; k < num_envs; ++k) {
    AntEnvConfig c = config;
    c.seed = base_seed_ + static_cast<std::uint64_t>(k);
    envs_.push_back(std::make_unique<AntEnv>(model, c));
  }
}

std::vector<JointObservation> VectorEnv::ResetAll() {
  std::vector<JointObservation> out;
  out.reserve(envs_.size());
  for (std::size_t k = 0; k < envs_.size(); ++k) out.push_back(envs_[k]->Reset(base_seed_ + k));
  return out;
}

VectorStep VectorEnv::StepAll(std::span<const JointAction> actions) {
  if (actions.size() != envs_.size()) {
    throw std::invalid_argument("VectorEnv::StepAll: " + std::to_string(actions.size()) + " actions for " +
                                std::to_string(envs_.size()) + " envs");
  }
  VectorStep step;
  step.results.reserve(envs_.size());
  step.observations.reserve(envs_.size());
  for (std::size_t k = 0; k < envs_.size(); ++k) {
    step.results.push_back(envs_[k]->Step(actions[k]));
    if (step.results.back().done()) {
      step.observations.push_back(envs_[k]->Reset());
    } else {
      step.observations.push_back(step.results.back().observations);
    }
  }
  return step;
}

void VectorEnv::SetMalfunction(int agent, const MalfunctionSpec& spec) {
  for (auto& env : envs_) env->SetMalfunction(agent, spec);
}

AntEnvStats VectorEnv::stats() const {
  AntEnvStats total;
  for (const auto& env : envs_) {
    const AntEnvStats& s = env->stats();
    total.steps += s.steps;
    total.episodes += s.episodes;
    total.flips += s.flips;
    total.diverged_episodes += s.diverged_episodes;
    total.non_finite_action_values += s.non_finite_action_values;
    total.clipped_action_values += s.clipped_action_values;
  }
  return total;
}

}  // namespace rqf
