// Small teams and random joint batches for the tests of the TD update and its stabilisers.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/learning/td_update.h"

namespace rqf::testing_util {

// The update's options with the exact (deterministic) order-2 maximiser, so that results are hand-checkable.
inline UpdateOptions ExactMaximizerOptions() {
  UpdateOptions options;
  options.maximizer.method = MaximizerMethod::kExactQuadratic;
  return options;
}

inline QFunctionalSpec SmallSpec() {
  QFunctionalSpec spec;
  spec.observation_dim = 4;
  spec.hidden_sizes = {6, 5};
  return spec;  // polynomial order 2 over 2-d actions: K = 6
}

template <typename Scalar>
JointBatch<Scalar> RandomBatch(int agents, int obs_dim, int batch_size, uint64_t seed) {
  JointBatch<Scalar> batch;
  batch.Resize(agents, obs_dim, 2, batch_size);
  Rng rng(seed);
  auto fill = [&](Matrix<Scalar>& m, double lo, double hi) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = Scalar(rng.Uniform(lo, hi));
  };
  for (int j = 0; j < agents; ++j) {
    fill(batch.observations[j], -1, 1);
    fill(batch.actions[j], -1, 1);
    fill(batch.next_observations[j], -1, 1);
  }
  for (int b = 0; b < batch_size; ++b) {
    batch.rewards[b] = Scalar(rng.Uniform(-2, 2));
    batch.terminals[b] = b % 3 == 0 ? Scalar(1) : Scalar(0);
  }
  return batch;
}

// A team whose target networks differ from the prediction networks, so that targets are not trivial.
template <typename Scalar>
std::vector<AgentNetworks<Scalar>> SmallTeam(int agents, uint64_t seed) {
  auto team = MakeTeam<Scalar>(agents, SmallSpec(), AdamOptions{}, Rng(seed));
  Rng noise(seed + 100);
  for (auto& agent : team) {
    auto& target = agent.target.network().parameters();
    for (Eigen::Index i = 0; i < target.size(); ++i) target[i] += Scalar(0.1 * noise.Normal());
  }
  return team;
}

// max_a' Q^target(s', a') of one agent at the batch's next states, and its maximising actions, by the exact
// (deterministic) maximiser.
inline void ExactTargetMax(const AgentNetworks<double>& agent, const Matrix<double>& next_observations,
                    Vector<double>* max_q, Matrix<double>* argmax) {
  MlpWorkspace<double> ws;
  agent.target.Coefficients(next_observations, &ws);
  ActionMaximizer<double> exact(agent.target.basis(), {MaximizerMethod::kExactQuadratic});
  Rng unused(0);
  exact.Maximize(ws.output(), unused, max_q, argmax);
}

// The analytic gradient of ComputeLossAndGradients against central finite differences, in double, for a
// 3-agent team with unequal team weights.
inline void ExpectLossGradientMatchesFiniteDifferences(UpdateRule rule, const UpdateOptions& options = {}) {
  const int agents = 3;
  auto team = SmallTeam<double>(agents, 1);
  const JointBatch<double> batch = RandomBatch<double>(agents, 4, 9, 2);
  const std::vector<double> weights = {1.7, 0.4, 2.5};
  TdUpdater<double> updater(options, nullptr);
  auto loss = [&] {
    Rng rng(42);  // the same candidate actions every time
    return updater.ComputeLossAndGradients(rule, team, batch, weights, rng).loss;
  };
  loss();
  std::vector<Vector<double>> analytic;
  for (int j = 0; j < agents; ++j) analytic.push_back(updater.gradient(j));

  const double h = 1e-6;
  for (int j = 0; j < agents; ++j) {
    auto& params = team[j].prediction.network().parameters();
    for (Eigen::Index p = 0; p < params.size(); ++p) {
      const double saved = params[p];
      params[p] = saved + h;
      const double up = loss();
      params[p] = saved - h;
      const double down = loss();
      params[p] = saved;
      const double numeric = (up - down) / (2 * h);
      ASSERT_NEAR(analytic[j][p], numeric, 1e-6 * std::max(1.0, std::abs(numeric)))
          << "agent " << j << " parameter " << p;
    }
  }
}

}  // namespace rqf::testing_util
