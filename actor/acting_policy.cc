#include "actor/acting_policy.h"

#include <algorithm>
#include <cstdlib>

#include <spdlog/spdlog.h>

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
  const Eigen::Index envs = observations.cols() / n;
  if (envs < 1 || envs * n != observations.cols()) {
    spdlog::critical("ActingPolicy: {} observation columns for {} agents", observations.cols(), n);
    std::abort();
  }
  coefficients_.resize(agents_[0].num_coefficients(), n * envs);
  for (int j = 0; j < n; ++j) {
    if (envs == 1) {
      agents_[j].Coefficients(observations.col(j), &workspace_);
    } else {
      agent_observations_.resize(observations.rows(), envs);
      for (Eigen::Index e = 0; e < envs; ++e) agent_observations_.col(e) = observations.col(e * n + j);
      agents_[j].Coefficients(agent_observations_, &workspace_);
    }
    coefficients_.middleCols(j * envs, envs) = workspace_.output();
  }
  maximizer_.Maximize(coefficients_, rng, &values_, &best_actions_);
  actions->resize(best_actions_.rows(), n * envs);
  for (int j = 0; j < n; ++j) {
    for (Eigen::Index e = 0; e < envs; ++e) actions->col(e * n + j) = best_actions_.col(j * envs + e);
  }
}

void ActingPolicy::Act(const MatrixRef<float>& observations, const ExplorationOptions& exploration, Rng& rng,
                       Matrix<float>* actions) {
  Greedy(observations, rng, actions);
  for (Eigen::Index j = 0; j < actions->cols(); ++j) {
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
