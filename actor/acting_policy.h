// ActingPolicy: how an actor picks the team's actions from the latest weights it holds.
//
// Each agent acts on its own observation with its own Q-functional (decentralised execution). The
// greedy action is max_a Q_j(o_j, a) by the configured ActionMaximizer. One call serves E environments
// at once: each agent's network runs once on its E observations (batch E, so its weights are read once),
// and the coefficients of all agents in all environments are stacked into one (K x N E) matrix, so that
// random search scores them all against ONE candidate set in one product. Exploration, as in the paper: with probability epsilon an agent takes
// a uniformly random action, otherwise its greedy action plus N(0, sigma^2) noise, clipped to [-1, 1].
//
// Thread safety: not thread-safe; one ActingPolicy per acting thread.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/learning/action_maximizer.h"
#include "common/eigen_types.h"
#include "common/learning/q_functional.h"
#include "common/rng.h"

namespace rqf {

struct ExplorationOptions {
  double epsilon = 0.0;         // probability of a uniformly random action, per agent and step
  double gaussian_sigma = 0.1;  // std of the noise on the greedy action (the paper's 0.1)
};

class ActingPolicy {
 public:
  ActingPolicy(int num_agents, const QFunctionalSpec& spec, const MaximizerSpec& maximizer);

  int num_agents() const { return static_cast<int>(agents_.size()); }
  int64_t parameters_per_agent() const { return agents_[0].network().num_parameters(); }

  // Replaces agent j's coefficient-network weights (the Mlp's flat layout). Returns false, changing
  // nothing, if the size is wrong.
  bool SetWeights(int agent, std::span<const float> parameters);
  QFunctional<float>& agent(int j) { return agents_[j]; }

  // observations: (obs_dim x num_agents E) for E >= 1 environments, environment-major: column
  // e * num_agents + j is agent j's observation in environment e. Writes actions (action_dim x
  // num_agents E) in the same layout. REQUIRES: the column count is a multiple of num_agents().
  void Act(const MatrixRef<float>& observations, const ExplorationOptions& exploration, Rng& rng,
           Matrix<float>* actions);
  // The greedy actions (no exploration), as evaluation episodes use. Same layout as Act.
  void Greedy(const MatrixRef<float>& observations, Rng& rng, Matrix<float>* actions);

 private:
  std::vector<QFunctional<float>> agents_;
  ActionMaximizer<float> maximizer_;  // refers to agents_[0].basis(); all agents share the spec
  MlpWorkspace<float> workspace_;
  Matrix<float> agent_observations_;  // (obs_dim x E): one agent's observations in the E environments
  Matrix<float> coefficients_;        // (K x num_agents E), column j E + e
  Matrix<float> best_actions_;        // (action_dim x num_agents E), column j E + e
  Vector<float> values_;
};

}  // namespace rqf
