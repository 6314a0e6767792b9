#include "common/learning/td_update.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/common/learning/td_update_test_util.h"

namespace rqf {
namespace {

using testing_util::ExactMaximizerOptions;
using testing_util::ExactTargetMax;
using testing_util::ExpectLossGradientMatchesFiniteDifferences;
using testing_util::RandomBatch;
using testing_util::SmallTeam;

TEST(TdUpdateTest, RelationalLossGradientMatchesFiniteDifferences) {
  ExpectLossGradientMatchesFiniteDifferences(UpdateRule::kRelational);
}

TEST(TdUpdateTest, IndependentLossGradientMatchesFiniteDifferences) {
  ExpectLossGradientMatchesFiniteDifferences(UpdateRule::kIndependent);
}

// Recomputes the TD loss from the agents' Q values by hand, with the exact (deterministic) maximiser.
double HandLoss(const std::vector<AgentNetworks<double>>& team, const JointBatch<double>& batch,
                const std::vector<double>& weights, double gamma) {
  const int b = batch.batch_size();
  Vector<double> q_team = Vector<double>::Zero(b), bootstrap = Vector<double>::Zero(b);
  for (size_t j = 0; j < team.size(); ++j) {
    MlpWorkspace<double> ws;
    Matrix<double> phi;
    Vector<double> q, max_q;
    team[j].prediction.Values(batch.observations[j], batch.actions[j], &ws, &phi, &q);
    ExactTargetMax(team[j], batch.next_observations[j], &max_q, nullptr);
    q_team += weights[j] * q;
    bootstrap += weights[j] * max_q;
  }
  double loss = 0;
  for (int i = 0; i < b; ++i) {
    const double y = batch.rewards[i] + gamma * (1.0 - batch.terminals[i]) * bootstrap[i];
    loss += (y - q_team[i]) * (y - q_team[i]) / b;
  }
  return loss;
}

TEST(TdUpdateTest, RelationalWithTheIdentityGraphIsThePlainSumOfAgents) {
  auto team = SmallTeam<double>(4, 3);
  const JointBatch<double> batch = RandomBatch<double>(4, 4, 16, 4);
  const UpdateOptions options = ExactMaximizerOptions();
  TdUpdater<double> updater(options, nullptr);
  Rng rng(0);
  const RelationalGraph identity = RelationalGraph::Identity(4);
  const double loss =
      updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, identity.team_weights(), rng).loss;
  EXPECT_NEAR(loss, HandLoss(team, batch, {1, 1, 1, 1}, options.gamma), 1e-10);
  // And the paper's graph weighs each agent by its in-degree, 4.
  const RelationalGraph before = RelationalGraph::PaperBefore(4);
  const double weighted =
      updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, before.team_weights(), rng).loss;
  EXPECT_NEAR(weighted, HandLoss(team, batch, {4, 4, 4, 4}, options.gamma), 1e-10);
}

TEST(TdUpdateTest, ATerminalTransitionDoesNotBootstrap) {
  auto team = SmallTeam<double>(2, 5);
  JointBatch<double> batch = RandomBatch<double>(2, 4, 8, 6);
  batch.terminals.setOnes();
  UpdateOptions options;
  TdUpdater<double> updater(options, nullptr);
  Rng rng(0);
  const std::vector<double> weights = {1.0, 1.0};
  const double loss = updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng).loss;
  // With terminal = 1 the target is the reward alone, whatever gamma and the target networks say.
  EXPECT_NEAR(loss, HandLoss(team, batch, weights, /*gamma=*/0.0), 1e-10);
  // A time-limit end is not terminal: terminal = 0 bootstraps.
  batch.terminals.setZero();
  const double bootstrapped = updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng).loss;
  EXPECT_GT(std::abs(bootstrapped - HandLoss(team, batch, weights, 0.0)), 1e-6);
}

TEST(TdUpdateTest, AnAgentWithZeroTeamWeightKeepsItsWeights) {
  auto team = SmallTeam<float>(3, 7);
  const JointBatch<float> batch = RandomBatch<float>(3, 4, 32, 8);
  std::string error;
  const auto graph = RelationalGraph::Create(3, {{0, 0, 1.0}, {1, 1, 1.0}, {0, 1, 0.5}}, &error);
  ASSERT_TRUE(graph) << error;
  ASSERT_EQ(graph->team_weights()[2], 0.0);
  std::vector<Vector<float>> before;
  for (auto& a : team) before.push_back(a.prediction.network().parameters());
  TdUpdater<float> updater(UpdateOptions{}, nullptr);
  Rng rng(1);
  for (int i = 0; i < 3; ++i) updater.RelationalUpdate(team, batch, *graph, rng);
  EXPECT_EQ(team[2].prediction.network().parameters(), before[2]);
  EXPECT_NE(team[0].prediction.network().parameters(), before[0]);
  EXPECT_NE(team[1].prediction.network().parameters(), before[1]);
}

TEST(TdUpdateTest, SoftUpdateMovesTheTargetATauFractionTowardsThePrediction) {
  auto team = SmallTeam<double>(1, 9);
  const JointBatch<double> batch = RandomBatch<double>(1, 4, 8, 10);
  const Vector<double> target_before = team[0].target.network().parameters();
  UpdateOptions options;
  options.tau = 0.25;
  TdUpdater<double> updater(options, nullptr);
  Rng rng(3);
  updater.IndependentUpdate(team, batch, rng);
  const Vector<double>& prediction = team[0].prediction.network().parameters();
  const Vector<double> expected = 0.25 * prediction + 0.75 * target_before;
  EXPECT_LT((team[0].target.network().parameters() - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TdUpdateTest, UpdatesAreBitIdenticalWhateverTheThreadCount) {
  const JointBatch<float> batch = RandomBatch<float>(4, 4, 64, 12);
  const RelationalGraph graph = RelationalGraph::PaperAfter(4, 1);
  auto run = [&](int threads, UpdateRule rule) {
    auto team = SmallTeam<float>(4, 13);
    ThreadPool pool(threads);
    TdUpdater<float> updater(UpdateOptions{}, &pool);
    Rng rng(99);
    std::vector<double> losses;
    for (int i = 0; i < 5; ++i) {
      losses.push_back(rule == UpdateRule::kRelational ? updater.RelationalUpdate(team, batch, graph, rng).loss
                                                       : updater.IndependentUpdate(team, batch, rng).loss);
    }
    std::vector<Vector<float>> params;
    for (auto& a : team) params.push_back(a.prediction.network().parameters());
    return std::make_pair(losses, params);
  };
  for (UpdateRule rule : {UpdateRule::kRelational, UpdateRule::kIndependent}) {
    const auto one = run(1, rule);
    const auto two = run(2, rule);
    EXPECT_EQ(one.first, two.first);
    EXPECT_EQ(one.second, two.second);
  }
}

TEST(TdUpdateTest, DiagnosticsReportLossQAndGradientNorms) {
  auto team = SmallTeam<double>(2, 14);
  const JointBatch<double> batch = RandomBatch<double>(2, 4, 16, 15);
  TdUpdater<double> updater(UpdateOptions{}, nullptr);
  Rng rng(4);
  const UpdateDiagnostics d = updater.IndependentUpdate(team, batch, rng);
  EXPECT_GT(d.loss, 0.0);
  EXPECT_GT(d.mean_abs_td, 0.0);
  ASSERT_EQ(d.agent_gradient_norm.size(), 2u);
  EXPECT_NEAR(d.gradient_norm, std::hypot(d.agent_gradient_norm[0], d.agent_gradient_norm[1]), 1e-12);
  EXPECT_NEAR(d.mean_q, 0.5 * (d.agent_mean_q[0] + d.agent_mean_q[1]), 1e-12);
}

TEST(TdUpdateTest, GreedyActionStatisticsAreThoseOfTheTargetNetworksMaximisingActions) {
  auto team = SmallTeam<double>(2, 21);
  const JointBatch<double> batch = RandomBatch<double>(2, 4, 32, 22);
  const UpdateOptions options = ExactMaximizerOptions();
  TdUpdater<double> updater(options, nullptr);
  Rng rng(5);
  const UpdateDiagnostics d = updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng);
  ASSERT_EQ(d.agent_greedy_square.size(), 2u);
  ASSERT_EQ(d.agent_greedy_saturation.size(), 2u);
  for (int j = 0; j < 2; ++j) {
    Vector<double> max_q;
    Matrix<double> argmax;
    ExactTargetMax(team[j], batch.next_observations[j], &max_q, &argmax);
    double square = 0;
    int saturated = 0;
    for (Eigen::Index i = 0; i < argmax.size(); ++i) {
      square += argmax.data()[i] * argmax.data()[i];
      saturated += std::abs(argmax.data()[i]) >= kSaturatedAction;
    }
    EXPECT_NEAR(d.agent_greedy_square[j], square / double(argmax.size()), 1e-12) << "agent " << j;
    EXPECT_DOUBLE_EQ(d.agent_greedy_saturation[j], saturated / double(argmax.size())) << "agent " << j;
    EXPECT_GT(d.agent_greedy_square[j], 0.0);
    EXPECT_LE(d.agent_greedy_square[j], 1.0);
  }
}

}  // namespace
}  // namespace rqf
