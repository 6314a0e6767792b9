#include "actor/acting_policy.h"

#include <algorithm>

namespace rqf {
namespace {

std::vector<QFunctional<float>> MakeAgents(int n, const QFunctionalSpec& spec) {
  std::vector<QFunctional<float>> agents;
  agents.reserve(n);
  for (int j = 0; j < n; ++j) agents.emplace_back(spec);
  return agents;
}

}  // namespace

ActingPolicy::ActingPolicy(int num_agents, const QFunctionalSpec& spec, const MaximizerSpec& maximizer)
    : agents_(MakeAgents(num_agents, spec)), maximizer_(agents_[0].basis(), maximizer) {}

bool ActingPolicy::SetWeights(int agent, std::span<const float> parameters) {
  if (agent < 0 || agent >= num_agents()) return false;
  auto& params = agents_[agent].network().parameters();
  if (static_cast<int64_t>(parameters.size()) != params.size()) return false;
  std::copy(parameters.begin(), parameters.end(), params.data());
  return true;
}

void ActingPolicy::Greedy(const MatrixRef<float>& observations, Rng& rng, Matrix<float>* actions) {
  const int n = num_agents();
  coefficients_.resize(agents_[0].num_coefficients(), n);
  for (int j = 0; j < n; ++j) {
    agents_[j].Coefficients(observations.col(j), &workspace_);
    coefficients_.col(j) = workspace_.output();
  }
  maximizer_.Maximize(coefficients_, rng, &values_, actions);
}

void ActingPolicy::Act(const MatrixRef<float>& observations, const ExplorationOptions& exploration, Rng& rng,
                       Matrix<float>* actions) {
  Greedy(observations, rng, actions);
  for (int j = 0; j < num_agents(); ++j) {
    if (exploration.epsilon > 0.0 && rng.Uniform() < exploration.epsilon) {
      for (Eigen::Index k = 0; k < actions->rows(); ++k) (*actions)(k, j) = float(rng.Uniform(-1.0, 1.0));
      continue;
    }
    if (exploration.gaussian_sigma > 0.0) {
      for (Eigen::Index k = 0; k < actions->rows(); ++k) {
        const double noisy = (*actions)(k, j) + exploration.gaussian_sigma * rng.Normal();
        (*actions)(k, j) = float(std::clamp(noisy, -1.0, 1.0));
      }
    }
  }
}

}  // namespace rqf
