#include "actor/checkpoint_policy.h"

#include <span>
#include <string>

#include "actor/ant_env.h"
#include "common/config/learning_specs.h"

namespace rqf {

StatusOr<std::unique_ptr<ActingPolicy>> LoadActingPolicy(const checkpoint::Checkpoint& checkpoint) {
  if (checkpoint.agents_size() != kNumAgents) {
    return InvalidArgumentError("the checkpoint holds " + std::to_string(checkpoint.agents_size()) +
                                " agents, the Ant has " + std::to_string(kNumAgents));
  }
  const config::RunConfig& config = checkpoint.config();
  auto policy = std::make_unique<ActingPolicy>(kNumAgents, QFunctionalSpecFromConfig(config, kObsDim, kActionDim),
                                               MaximizerSpecFromConfig(config));
  for (int j = 0; j < kNumAgents; ++j) {
    const auto& p = checkpoint.agents(j).prediction();
    if (!policy->SetWeights(j, std::span<const float>(p.data(), size_t(p.size())))) {
      return InvalidArgumentError("agent " + std::to_string(j) + "'s weights (" + std::to_string(p.size()) +
                                  " values) do not fit the config's network (" +
                                  std::to_string(policy->parameters_per_agent()) + ")");
    }
  }
  return policy;
}

}  // namespace rqf
