// The bootstrap value of an agent whose action no longer reaches the ant
// (JointBatch::applied_action_bootstrap, learner.malfunctioned_agent_target APPLIED): in the marked samples
// V_k(s') = Q_k^target(s'_k, 0), elsewhere the target's max — checked by hand against the loss for RQF (the
// paper's after-graph), SUM (the identity graph) and IQF.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/learning/td_update.h"
#include "tests/common/learning/td_update_test_util.h"

namespace rqf {
namespace {

using testing_util::ExactMaximizerOptions;
using testing_util::ExactTargetMax;
using testing_util::RandomBatch;
using testing_util::SmallTeam;

constexpr int kAgents = 4;
constexpr int kBroken = 1;
constexpr int kBatch = 12;

// Q_j^target(s'_j, 0) at every next state of the batch.
Vector<double> TargetAtZeroAction(const AgentNetworks<double>& agent,
                                  const Matrix<double>& next_observations) {
  const Matrix<double> zeros = Matrix<double>::Zero(2, next_observations.cols());
  MlpWorkspace<double> ws;
  Matrix<double> phi;
  Vector<double> q;
  agent.target.Values(next_observations, zeros, &ws, &phi, &q);
  return q;
}

// Agent j's bootstrap value per sample: at the zero action where `marks` says so, else the exact max.
Vector<double> HandBootstrap(const AgentNetworks<double>& agent, const Matrix<double>& next_observations,
                             const Vector<double>& marks) {
  Vector<double> max_q;
  ExactTargetMax(agent, next_observations, &max_q, nullptr);
  if (marks.size() == 0) return max_q;
  const Vector<double> at_zero = TargetAtZeroAction(agent, next_observations);
  for (int b = 0; b < max_q.size(); ++b) {
    if (marks[b] != 0) max_q[b] = at_zero[b];
  }
  return max_q;
}

std::vector<Vector<double>> Predictions(const std::vector<AgentNetworks<double>>& team,
                                        const JointBatch<double>& batch) {
  std::vector<Vector<double>> q(team.size());
  for (size_t j = 0; j < team.size(); ++j) {
    MlpWorkspace<double> ws;
    Matrix<double> phi;
    team[j].prediction.Values(batch.observations[j], batch.actions[j], &ws, &phi, &q[j]);
  }
  return q;
}

double HandRelationalLoss(const std::vector<AgentNetworks<double>>& team, const JointBatch<double>& batch,
                          const std::vector<double>& weights, double gamma) {
  const std::vector<Vector<double>> q = Predictions(team, batch);
  Vector<double> q_team = Vector<double>::Zero(kBatch), bootstrap = Vector<double>::Zero(kBatch);
  for (int j = 0; j < kAgents; ++j) {
    const Vector<double> none;
    const Vector<double>& marks =
        batch.applied_action_bootstrap.empty() ? none : batch.applied_action_bootstrap[j];
    q_team += weights[j] * q[j];
    bootstrap += weights[j] * HandBootstrap(team[j], batch.next_observations[j], marks);
  }
  double loss = 0;
  for (int b = 0; b < kBatch; ++b) {
    const double td = batch.rewards[b] + gamma * (1 - batch.terminals[b]) * bootstrap[b] - q_team[b];
    loss += td * td / kBatch;
  }
  return loss;
}

double HandIndependentLoss(const std::vector<AgentNetworks<double>>& team, const JointBatch<double>& batch,
                           double gamma) {
  const std::vector<Vector<double>> q = Predictions(team, batch);
  double loss = 0;
  for (int j = 0; j < kAgents; ++j) {
    const Vector<double> none;
    const Vector<double>& marks =
        batch.applied_action_bootstrap.empty() ? none : batch.applied_action_bootstrap[j];
    const Vector<double> v = HandBootstrap(team[j], batch.next_observations[j], marks);
    for (int b = 0; b < kBatch; ++b) {
      const double td = batch.rewards[b] + gamma * (1 - batch.terminals[b]) * v[b] - q[j][b];
      loss += td * td / kBatch;
    }
  }
  return loss;
}

// The broken agent's samples after the malfunction (every other one) marked, the rest unmarked.
JointBatch<double> BatchWithBrokenAgent() {
  JointBatch<double> batch = RandomBatch<double>(kAgents, 4, kBatch, 7);
  batch.applied_action_bootstrap.resize(kAgents);
  batch.applied_action_bootstrap[kBroken] = Vector<double>::Zero(kBatch);
  for (int b = 0; b < kBatch; b += 2) batch.applied_action_bootstrap[kBroken][b] = 1;
  return batch;
}

TEST(AppliedActionBootstrapTest, RelationalTargetValuesTheBrokenAgentAtTheZeroActionInMarkedSamples) {
  const auto team = SmallTeam<double>(kAgents, 3);
  const JointBatch<double> batch = BatchWithBrokenAgent();
  const UpdateOptions options = ExactMaximizerOptions();
  TdUpdater<double> updater(options, nullptr);
  const RelationalGraph after = RelationalGraph::PaperAfter(kAgents, kBroken);
  Rng rng(0);
  const UpdateDiagnostics d =
      updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, after.team_weights(), rng);
  EXPECT_NEAR(d.loss, HandRelationalLoss(team, batch, after.team_weights(), options.gamma), 1e-10);
  EXPECT_DOUBLE_EQ(d.agent_applied_fraction[kBroken], 0.5);
  EXPECT_DOUBLE_EQ(d.agent_applied_fraction[0], 0.0);
  // And the diagnostics' target value is the bootstrap value used.
  const Vector<double> v =
      HandBootstrap(team[kBroken], batch.next_observations[kBroken], batch.applied_action_bootstrap[kBroken]);
  EXPECT_NEAR(d.agent_mean_target_max[kBroken], v.mean(), 1e-12);
}

TEST(AppliedActionBootstrapTest, SumTargetValuesTheBrokenAgentAtTheZeroActionInMarkedSamples) {
  const auto team = SmallTeam<double>(kAgents, 4);
  const JointBatch<double> batch = BatchWithBrokenAgent();
  const UpdateOptions options = ExactMaximizerOptions();
  TdUpdater<double> updater(options, nullptr);
  const RelationalGraph identity = RelationalGraph::Identity(kAgents);
  Rng rng(0);
  const double loss =
      updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, identity.team_weights(), rng)
          .loss;
  EXPECT_NEAR(loss, HandRelationalLoss(team, batch, identity.team_weights(), options.gamma), 1e-10);
}

TEST(AppliedActionBootstrapTest, IndependentTargetValuesTheBrokenAgentAtTheZeroActionInMarkedSamples) {
  const auto team = SmallTeam<double>(kAgents, 5);
  const JointBatch<double> batch = BatchWithBrokenAgent();
  const UpdateOptions options = ExactMaximizerOptions();
  TdUpdater<double> updater(options, nullptr);
  Rng rng(0);
  const double loss = updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng).loss;
  EXPECT_NEAR(loss, HandIndependentLoss(team, batch, options.gamma), 1e-10);
}

TEST(AppliedActionBootstrapTest, WithoutMarksEveryAgentTakesTheMax) {
  const auto team = SmallTeam<double>(kAgents, 6);
  JointBatch<double> marked = BatchWithBrokenAgent();
  JointBatch<double> unmarked = marked;
  unmarked.applied_action_bootstrap.clear();
  JointBatch<double> all_zero = marked;
  all_zero.applied_action_bootstrap[kBroken].setZero();
  TdUpdater<double> updater(ExactMaximizerOptions(), nullptr);
  auto loss = [&](const JointBatch<double>& batch) {
    Rng rng(0);
    return updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng).loss;
  };
  EXPECT_EQ(loss(unmarked), loss(all_zero));
  EXPECT_NE(loss(unmarked), loss(marked));
  EXPECT_NEAR(loss(unmarked), HandIndependentLoss(team, unmarked, 0.99), 1e-10);
}

TEST(AppliedActionBootstrapTest, TheAppliedValueReplacesEveryTargetRuleIncludingTopFractionMean) {
  // With kTopFractionMean the unmarked samples take the top-fraction mean; the marked ones still the zero
  // action.
  auto team = SmallTeam<float>(kAgents, 8);
  JointBatch<float> batch = RandomBatch<float>(kAgents, 4, kBatch, 9);
  batch.applied_action_bootstrap.assign(kAgents, Vector<float>());
  batch.applied_action_bootstrap[kBroken] = Vector<float>::Ones(kBatch);
  UpdateOptions options;
  options.target = BootstrapTarget::kTopFractionMean;
  options.top_fraction = 0.05;
  TdUpdater<float> updater(options, nullptr);
  Rng rng(1);
  const UpdateDiagnostics d = updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng);
  MlpWorkspace<float> ws;
  Matrix<float> phi;
  Vector<float> at_zero;
  team[kBroken].target.Values(batch.next_observations[kBroken], Matrix<float>::Zero(2, kBatch), &ws, &phi,
                              &at_zero);
  EXPECT_NEAR(d.agent_mean_target_max[kBroken], double(at_zero.mean()), 1e-5);
  EXPECT_DOUBLE_EQ(d.agent_applied_fraction[kBroken], 1.0);
}

TEST(AppliedActionBootstrapTest, MarksOfTheWrongShapeAreRefused) {
  const auto team = SmallTeam<double>(kAgents, 3);
  JointBatch<double> batch = BatchWithBrokenAgent();
  batch.applied_action_bootstrap[kBroken].resize(kBatch - 1);
  TdUpdater<double> updater(ExactMaximizerOptions(), nullptr);
  Rng rng(0);
  // (spdlog's critical message goes to stdout, which a death test does not match.)
  EXPECT_DEATH(updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng), "");
}

}  // namespace
}  // namespace rqf
