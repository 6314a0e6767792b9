// Learning sanity: a continuous one-step team task with a known best joint action, solved by RQF and by
// IQF from uniformly random experience.
//
// Each agent j picks a_j in [-1, 1]^2; the team reward is r = 1 - sum_j |a_j - a*_j|^2, and every step
// ends the episode (terminal), so the TD target is r itself. The best joint action is (a*_1, .., a*_N).
#include <chrono>
#include <cmath>

#include <gtest/gtest.h>

#include "common/learning/td_update.h"

namespace rqf {
namespace {

constexpr int kAgents = 3;
constexpr int kObsDim = 3;
const double kBest[kAgents][2] = {{0.5, -0.3}, {-0.6, 0.2}, {0.1, 0.7}};

// Fresh uniformly random experience each time: with a fixed data set, IQF's networks would fit the
// noise that the other agents' actions put into each agent's reward.
void SampleBatch(int size, Rng& rng, JointBatch<float>* batch) {
  JointBatch<float>& d = *batch;
  d.Resize(kAgents, kObsDim, 2, size);
  for (int i = 0; i < size; ++i) {
    double r = 1.0;
    for (int j = 0; j < kAgents; ++j) {
      for (int k = 0; k < kObsDim; ++k) {
        d.observations[j](k, i) = float(rng.Uniform(-1, 1));
        d.next_observations[j](k, i) = float(rng.Uniform(-1, 1));
      }
      for (int k = 0; k < 2; ++k) {
        const double a = rng.Uniform(-1, 1);
        d.actions[j](k, i) = float(a);
        r -= (a - kBest[j][k]) * (a - kBest[j][k]);
      }
    }
    d.rewards[i] = float(r);
    d.terminals[i] = 1.0f;
  }
}

// Trains for a bounded number of updates (and at most 120 s) and returns the largest distance between an
// agent's greedy action and its best action over some test states.
double TrainAndMeasureGreedyError(UpdateRule rule) {
  QFunctionalSpec spec;
  spec.observation_dim = kObsDim;
  spec.hidden_sizes = {32, 32};
  AdamOptions adam;
  adam.learning_rate = 1e-3;
  auto team = MakeTeam<float>(kAgents, spec, adam, Rng(1));
  Rng rng(2);
  ThreadPool pool(2);
  TdUpdater<float> updater(UpdateOptions{}, &pool);
  const RelationalGraph graph = RelationalGraph::PaperBefore(kAgents);
  JointBatch<float> batch;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  for (int update = 0; update < 6000 && std::chrono::steady_clock::now() < deadline; ++update) {
    SampleBatch(256, rng, &batch);
    if (rule == UpdateRule::kRelational) {
      updater.RelationalUpdate(team, batch, graph, rng);
    } else {
      updater.IndependentUpdate(team, batch, rng);
    }
  }
  double worst = 0.0;
  Matrix<float> states = Matrix<float>::Random(kObsDim, 16);
  for (int j = 0; j < kAgents; ++j) {
    MlpWorkspace<float> ws;
    team[j].prediction.Coefficients(states, &ws);
    ActionMaximizer<float> exact(team[j].prediction.basis(), {MaximizerMethod::kExactQuadratic});
    Vector<float> values;
    Matrix<float> actions;
    exact.Maximize(ws.output(), rng, &values, &actions);
    for (int s = 0; s < states.cols(); ++s) {
      worst = std::max(worst, std::hypot(actions(0, s) - kBest[j][0], actions(1, s) - kBest[j][1]));
    }
  }
  return worst;
}

TEST(LearningSanityTest, RelationalQFunctionalsFindTheBestJointAction) {
  EXPECT_LT(TrainAndMeasureGreedyError(UpdateRule::kRelational), 0.1);
}

TEST(LearningSanityTest, IndependentQFunctionalsFindTheBestJointAction) {
  EXPECT_LT(TrainAndMeasureGreedyError(UpdateRule::kIndependent), 0.1);
}

}  // namespace
}  // namespace rqf
