// The stabilisers of the TD update (none is in the paper): the Huber loss, the double-Q and top-fraction-mean
// bootstrap targets, the global gradient-norm clip, the reward clip and scale, per-sample (n-step) bootstrap
// discounts, normalised team weights and the agents' share loss, each against a hand computation or an equivalent update.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/learning/td_loss.h"
#include "common/learning/td_update.h"
#include "tests/common/learning/td_update_test_util.h"

namespace rqf {
namespace {

using testing_util::ExactMaximizerOptions;
using testing_util::ExactTargetMax;
using testing_util::ExpectLossGradientMatchesFiniteDifferences;
using testing_util::RandomBatch;
using testing_util::SmallTeam;

TEST(TdLossTest, HuberIsHalfTheSquareInsideDeltaAndLinearOutside) {
  const TdLossSpec huber{TdLoss::kHuber, /*huber_delta=*/1.0};
  Vector<double> td(4);
  td << -3.0, -0.5, 0.2, 2.0;
  Vector<double> d_loss;
  const double loss = TdLossAndGradient(huber, td, &d_loss);
  // h(-3) = 1 * (3 - 0.5) = 2.5; h(-0.5) = 0.125; h(0.2) = 0.02; h(2) = 1.5.
  EXPECT_NEAR(loss, (2.5 + 0.125 + 0.02 + 1.5) / 4, 1e-15);
  // dh/de = clamp(e, -1, 1), over B = 4.
  EXPECT_NEAR(d_loss[0], -0.25, 1e-15);
  EXPECT_NEAR(d_loss[1], -0.125, 1e-15);
  EXPECT_NEAR(d_loss[2], 0.05, 1e-15);
  EXPECT_NEAR(d_loss[3], 0.25, 1e-15);
}

TEST(TdLossTest, HubersGradientMatchesFiniteDifferencesOnBothSidesOfDelta) {
  const TdLossSpec huber{TdLoss::kHuber, /*huber_delta=*/0.7};
  Vector<double> td(6);
  td << -2.1, -0.69, -0.1, 0.3, 0.71, 4.0;  // outside, inside, inside, inside, outside, outside
  Vector<double> d_loss;
  TdLossAndGradient(huber, td, &d_loss);
  const double h = 1e-7;
  for (Eigen::Index b = 0; b < td.size(); ++b) {
    Vector<double> up = td, down = td;
    up[b] += h;
    down[b] -= h;
    const double numeric =
        (TdLossAndGradient<double>(huber, up, nullptr) - TdLossAndGradient<double>(huber, down, nullptr)) / (2 * h);
    EXPECT_NEAR(d_loss[b], numeric, 1e-8) << "td " << td[b];
  }
}

TEST(TdLossTest, SquaredIsTheMeanSquare) {
  Vector<double> td(3);
  td << 1.0, -2.0, 3.0;
  Vector<double> d_loss;
  EXPECT_NEAR(TdLossAndGradient(TdLossSpec{}, td, &d_loss), 14.0 / 3, 1e-15);
  EXPECT_NEAR(d_loss[1], -4.0 / 3, 1e-15);
}

// The team and batch of ExpectLossGradientMatchesFiniteDifferences.
constexpr int kFdAgents = 3;
const std::vector<double> kFdWeights = {1.7, 0.4, 2.5};

// Huber with delta at the mean |TD error| of the finite-difference case (squared loss): unless all errors are
// equal in size, some lie inside delta and some beyond, so both branches are differentiated.
UpdateOptions HuberInsideTheTdRange(UpdateRule rule) {
  auto team = SmallTeam<double>(kFdAgents, 1);
  const JointBatch<double> batch = RandomBatch<double>(kFdAgents, 4, 9, 2);
  TdUpdater<double> updater(UpdateOptions{}, nullptr);
  Rng rng(42);
  UpdateOptions options;
  options.loss = {TdLoss::kHuber,
                  updater.ComputeLossAndGradients(rule, team, batch, kFdWeights, rng).mean_abs_td};
  return options;
}

// h(e) <= e^2 / 2 with equality iff |e| <= delta, and h(e) >= delta (|e| - delta / 2) with equality iff
// |e| >= delta: strict inequalities both ways mean the case has errors on both sides of the threshold.
TEST(TdStabilisersTest, TheFiniteDifferenceCaseHasTdErrorsOnBothSidesOfTheHuberThreshold) {
  auto team = SmallTeam<double>(kFdAgents, 1);
  const JointBatch<double> batch = RandomBatch<double>(kFdAgents, 4, 9, 2);
  for (UpdateRule rule : {UpdateRule::kRelational, UpdateRule::kIndependent}) {
    const UpdateOptions huber = HuberInsideTheTdRange(rule);
    const double delta = huber.loss.huber_delta;
    const double terms = rule == UpdateRule::kRelational ? 1 : kFdAgents;  // IQF sums the agents' losses
    TdUpdater<double> squared_updater(UpdateOptions{}, nullptr), huber_updater(huber, nullptr);
    Rng rng1(42), rng2(42);
    const UpdateDiagnostics squared = squared_updater.ComputeLossAndGradients(rule, team, batch, kFdWeights, rng1);
    const UpdateDiagnostics smooth = huber_updater.ComputeLossAndGradients(rule, team, batch, kFdWeights, rng2);
    EXPECT_LT(smooth.loss, squared.loss / 2 - 1e-6);
    EXPECT_GT(smooth.loss, terms * delta * (smooth.mean_abs_td - delta / 2) + 1e-6);
  }
}

TEST(TdStabilisersTest, RelationalHuberGradientMatchesFiniteDifferences) {
  ExpectLossGradientMatchesFiniteDifferences(UpdateRule::kRelational, HuberInsideTheTdRange(UpdateRule::kRelational));
}

TEST(TdStabilisersTest, IndependentHuberGradientMatchesFiniteDifferences) {
  ExpectLossGradientMatchesFiniteDifferences(UpdateRule::kIndependent,
                                             HuberInsideTheTdRange(UpdateRule::kIndependent));
}

TEST(TdStabilisersTest, HuberWithAHugeDeltaIsHalfTheSquaredLoss) {
  auto team = SmallTeam<double>(2, 3);
  const JointBatch<double> batch = RandomBatch<double>(2, 4, 16, 4);
  UpdateOptions huber = ExactMaximizerOptions();
  huber.loss = {TdLoss::kHuber, 1e6};
  TdUpdater<double> squared_updater(ExactMaximizerOptions(), nullptr), huber_updater(huber, nullptr);
  Rng rng1(0), rng2(0);
  const std::vector<double> weights = {1.0, 0.3};
  const double squared =
      squared_updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng1).loss;
  const double smooth = huber_updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng2).loss;
  EXPECT_NEAR(smooth, squared / 2, 1e-12);
  for (int j = 0; j < 2; ++j) {
    EXPECT_LT((huber_updater.gradient(j) - squared_updater.gradient(j) / 2).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(TdStabilisersTest, DoubleTargetTakesThePredictionsArgmaxAndTheTargetsValue) {
  const int agents = 2;
  auto team = SmallTeam<double>(agents, 21);  // target = prediction + noise: the two networks disagree
  const JointBatch<double> batch = RandomBatch<double>(agents, 4, 32, 22);
  UpdateOptions options = ExactMaximizerOptions();
  options.target = BootstrapTarget::kDouble;
  TdUpdater<double> updater(options, nullptr);
  Rng rng(5);
  const UpdateDiagnostics d = updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng);
  for (int j = 0; j < agents; ++j) {
    // a'* by the prediction network (exactly), valued by the target network.
    MlpWorkspace<double> prediction_ws, target_ws;
    team[j].prediction.Coefficients(batch.next_observations[j], &prediction_ws);
    team[j].target.Coefficients(batch.next_observations[j], &target_ws);
    ActionMaximizer<double> exact(team[j].prediction.basis(), {MaximizerMethod::kExactQuadratic});
    Rng unused(0);
    Vector<double> prediction_max;
    Matrix<double> prediction_argmax;
    exact.Maximize(prediction_ws.output(), unused, &prediction_max, &prediction_argmax);
    const Matrix<double> phi = team[j].target.basis().Evaluate(prediction_argmax);
    double value_sum = 0;
    for (int b = 0; b < batch.batch_size(); ++b) value_sum += phi.col(b).dot(target_ws.output().col(b));
    EXPECT_NEAR(d.agent_mean_target_max[j], value_sum / batch.batch_size(), 1e-12) << "agent " << j;

    // The case is one where the networks disagree: the target's own maximum is higher somewhere, and never
    // lower (the double value is the target's value at some action of the box).
    Vector<double> target_max;
    Matrix<double> target_argmax;
    ExactTargetMax(team[j], batch.next_observations[j], &target_max, &target_argmax);
    EXPECT_GT((prediction_argmax - target_argmax).cwiseAbs().maxCoeff(), 0.1) << "agent " << j;
    EXPECT_LT(d.agent_mean_target_max[j], target_max.mean() - 1e-6) << "agent " << j;
  }
}

TEST(TdStabilisersTest, TopFractionMeanOfOneSampleIsTheMaxTarget) {
  auto team = SmallTeam<double>(2, 31);
  const JointBatch<double> batch = RandomBatch<double>(2, 4, 16, 32);
  UpdateOptions max_options;
  max_options.maximizer.num_samples = 200;
  UpdateOptions top_options = max_options;
  top_options.target = BootstrapTarget::kTopFractionMean;
  top_options.top_fraction = 1.0 / 200;  // one sample: the best
  ASSERT_EQ(top_options.TopCount(), 1);
  TdUpdater<double> max_updater(max_options, nullptr), top_updater(top_options, nullptr);
  Rng rng1(8), rng2(8);
  const auto a = max_updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng1);
  const auto b = top_updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng2);
  EXPECT_EQ(a.loss, b.loss);
  EXPECT_EQ(a.agent_mean_target_max, b.agent_mean_target_max);
}

TEST(TdStabilisersTest, TopFractionMeanLiesBetweenTheMeanOfAllSamplesAndTheMax) {
  auto team = SmallTeam<double>(1, 33);
  const JointBatch<double> batch = RandomBatch<double>(1, 4, 16, 34);
  UpdateOptions options;
  options.maximizer.num_samples = 1000;
  auto target_mean = [&](BootstrapTarget target, double fraction) {
    UpdateOptions o = options;
    o.target = target;
    o.top_fraction = fraction;
    TdUpdater<double> updater(o, nullptr);
    Rng rng(9);
    return updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng).agent_mean_target_max[0];
  };
  const double max = target_mean(BootstrapTarget::kMax, 0);
  const double top1 = target_mean(BootstrapTarget::kTopFractionMean, 0.01);  // the Q-functionals code's 10 of 1000
  const double all = target_mean(BootstrapTarget::kTopFractionMean, 1.0);
  EXPECT_LT(top1, max);
  EXPECT_LT(all, top1);
}

TEST(TdStabilisersTest, TheGradientClipBoundsTheGlobalNormAndKeepsTheDirection) {
  auto team = SmallTeam<double>(3, 41);
  const JointBatch<double> batch = RandomBatch<double>(3, 4, 16, 42);
  const std::vector<double> weights = {1.0, 2.0, 0.5};
  TdUpdater<double> free_updater(ExactMaximizerOptions(), nullptr);
  Rng rng(1);
  const UpdateDiagnostics free = free_updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng);
  ASSERT_GT(free.gradient_norm, 0.0);
  EXPECT_FALSE(free.gradient_clipped);

  UpdateOptions clipped_options = ExactMaximizerOptions();
  clipped_options.max_gradient_norm = free.gradient_norm / 4;
  TdUpdater<double> clipped_updater(clipped_options, nullptr);
  const UpdateDiagnostics clipped =
      clipped_updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng);
  EXPECT_TRUE(clipped.gradient_clipped);
  EXPECT_DOUBLE_EQ(clipped.gradient_norm, free.gradient_norm);  // the diagnostics report the norm before the clip
  double norm2 = 0;
  for (int j = 0; j < 3; ++j) {
    norm2 += clipped_updater.gradient(j).squaredNorm();
    EXPECT_LT((clipped_updater.gradient(j) - free_updater.gradient(j) / 4).cwiseAbs().maxCoeff(), 1e-15);
  }
  EXPECT_NEAR(std::sqrt(norm2), clipped_options.max_gradient_norm, 1e-12);

  // A bound above the norm changes nothing.
  UpdateOptions loose = ExactMaximizerOptions();
  loose.max_gradient_norm = free.gradient_norm * 2;
  TdUpdater<double> loose_updater(loose, nullptr);
  EXPECT_FALSE(loose_updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng).gradient_clipped);
  EXPECT_EQ(loose_updater.gradient(1), free_updater.gradient(1));
}

TEST(TdStabilisersTest, TheRewardClipBoundsTheRewardInTheTarget) {
  auto team = SmallTeam<double>(1, 51);
  JointBatch<double> batch = RandomBatch<double>(1, 4, 8, 52);
  batch.terminals.setOnes();  // y = r: the loss is mean (clip(r) - Q)^2
  UpdateOptions options = ExactMaximizerOptions();
  options.reward_clip = 0.5;
  TdUpdater<double> updater(options, nullptr);
  Rng rng(2);
  const double loss = updater.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng).loss;
  MlpWorkspace<double> ws;
  Matrix<double> phi;
  Vector<double> q;
  team[0].prediction.Values(batch.observations[0], batch.actions[0], &ws, &phi, &q);
  double hand = 0;
  int clipped = 0;
  for (int b = 0; b < 8; ++b) {
    const double r = std::clamp(batch.rewards[b], -0.5, 0.5);
    clipped += r != batch.rewards[b];
    hand += (r - q[b]) * (r - q[b]) / 8;
  }
  EXPECT_GT(clipped, 0);  // the case clips something
  EXPECT_NEAR(loss, hand, 1e-12);
}

TEST(TdStabilisersTest, TheRewardScaleMultipliesTheClippedRewardInTheTarget) {
  auto team = SmallTeam<double>(3, 61);
  const JointBatch<double> batch = RandomBatch<double>(3, 4, 9, 62);
  UpdateOptions scaled = ExactMaximizerOptions();
  scaled.reward_clip = 1.5;
  scaled.reward_scale = 0.1;
  // The same update on a batch whose rewards are already clip(r) * 0.1.
  JointBatch<double> premultiplied = batch;
  premultiplied.rewards = 0.1 * batch.rewards.array().max(-1.5).min(1.5).matrix();
  for (UpdateRule rule : {UpdateRule::kRelational, UpdateRule::kIndependent}) {
    TdUpdater<double> with_scale(scaled, nullptr), without(ExactMaximizerOptions(), nullptr);
    Rng rng_a(3), rng_b(3);
    const double a = with_scale.ComputeLossAndGradients(rule, team, batch, kFdWeights, rng_a).loss;
    const double b = without.ComputeLossAndGradients(rule, team, premultiplied, kFdWeights, rng_b).loss;
    EXPECT_NEAR(a, b, 1e-12);
    for (int j = 0; j < 3; ++j) EXPECT_TRUE(with_scale.gradient(j).isApprox(without.gradient(j), 1e-12));
  }
}

TEST(TdStabilisersTest, PerSampleBootstrapDiscountsReplaceGamma) {
  auto team = SmallTeam<double>(3, 63);
  JointBatch<double> batch = RandomBatch<double>(3, 4, 9, 64);
  UpdateOptions gamma_half = ExactMaximizerOptions();
  gamma_half.gamma = 0.5;
  // Every sample's discount 0.5 with the options' gamma 0.99 is the update with gamma 0.5.
  JointBatch<double> discounted = batch;
  discounted.bootstrap_discounts = Vector<double>::Constant(9, 0.5);
  TdUpdater<double> by_options(gamma_half, nullptr), by_batch(ExactMaximizerOptions(), nullptr);
  Rng rng_a(4), rng_b(4);
  const double a = by_options.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, kFdWeights, rng_a).loss;
  const double b =
      by_batch.ComputeLossAndGradients(UpdateRule::kRelational, team, discounted, kFdWeights, rng_b).loss;
  EXPECT_NEAR(a, b, 1e-12);
  // Discounts of 0 bootstrap nothing, as when every sample is terminal.
  discounted.bootstrap_discounts.setZero();
  batch.terminals.setOnes();
  TdUpdater<double> terminal(ExactMaximizerOptions(), nullptr), zero(ExactMaximizerOptions(), nullptr);
  Rng rng_c(4), rng_d(4);
  EXPECT_NEAR(terminal.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng_c).loss,
              zero.ComputeLossAndGradients(UpdateRule::kIndependent, team, discounted, {}, rng_d).loss, 1e-12);
}

TEST(TdStabilisersTest, ATeamWeightMeanOfOneMakesPaperBeforeTheSum) {
  const int agents = 4;
  QFunctionalSpec spec = testing_util::SmallSpec();
  auto normalized_team = MakeTeam<double>(agents, spec, AdamOptions{}, Rng(71));
  auto sum_team = normalized_team;
  const JointBatch<double> batch = RandomBatch<double>(agents, 4, 9, 72);
  UpdateOptions normalized = ExactMaximizerOptions();
  normalized.team_weight_mean = 1;
  TdUpdater<double> a(normalized, nullptr), b(ExactMaximizerOptions(), nullptr);
  Rng rng_a(5), rng_b(5);
  const UpdateDiagnostics da = a.RelationalUpdate(normalized_team, batch, RelationalGraph::PaperBefore(agents), rng_a);
  const UpdateDiagnostics db = b.RelationalUpdate(sum_team, batch, RelationalGraph::Identity(agents), rng_b);
  EXPECT_NEAR(da.loss, db.loss, 1e-12);
  for (int j = 0; j < agents; ++j) {
    EXPECT_TRUE(normalized_team[j].prediction.network().parameters().isApprox(
        sum_team[j].prediction.network().parameters(), 1e-12));
  }
}

TEST(TdStabilisersTest, ATeamWeightMeanScalesPaperAftersWeightsAndKeepsTheirRatios) {
  const int agents = 4;
  // PAPER_AFTER(0): c = (0.4, 4, 4, 4), mean 3.1; with a mean of 0.25 each is multiplied by 0.25 / 3.1.
  const RelationalGraph after = RelationalGraph::PaperAfter(agents, 0);
  const double k = 0.25 / 3.1;
  const std::vector<double> scaled = {0.4 * k, 4 * k, 4 * k, 4 * k};
  auto team_a = MakeTeam<double>(agents, testing_util::SmallSpec(), AdamOptions{}, Rng(73));
  auto team_b = team_a;
  const JointBatch<double> batch = RandomBatch<double>(agents, 4, 9, 74);
  UpdateOptions mean = ExactMaximizerOptions();
  mean.team_weight_mean = 0.25;
  TdUpdater<double> a(mean, nullptr), b(ExactMaximizerOptions(), nullptr);
  Rng rng_a(6), rng_b(6);
  const double loss_a = a.RelationalUpdate(team_a, batch, after, rng_a).loss;
  const double loss_b = b.ComputeLossAndGradients(UpdateRule::kRelational, team_b, batch, scaled, rng_b).loss;
  EXPECT_NEAR(loss_a, loss_b, 1e-12);
}

TEST(TdStabilisersTest, RelationalShareLossGradientMatchesFiniteDifferences) {
  UpdateOptions share;
  share.share_loss_weight = 0.7;
  ExpectLossGradientMatchesFiniteDifferences(UpdateRule::kRelational, share);
  share.loss = HuberInsideTheTdRange(UpdateRule::kRelational).loss;
  ExpectLossGradientMatchesFiniteDifferences(UpdateRule::kRelational, share);
}

// The share term by hand (the squared loss is the mean square):
//   share_loss_weight * sum_j mean_b (r_b / C + gamma (1 - d_b) V_j(s'_b) - Q_j(s_b, a_b))^2,  C = sum_k c_k,
// added to the team loss, which is itself unchanged.
TEST(TdStabilisersTest, TheShareLossIsEachAgentsTdLossOnAnEvenShareOfTheTeamReward) {
  auto team = SmallTeam<double>(kFdAgents, 81);
  const JointBatch<double> batch = RandomBatch<double>(kFdAgents, 4, 9, 82);
  UpdateOptions share = ExactMaximizerOptions();
  share.share_loss_weight = 0.5;
  TdUpdater<double> with_share(share, nullptr), team_only(ExactMaximizerOptions(), nullptr);
  Rng rng_a(7), rng_b(7);
  const UpdateDiagnostics a = with_share.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, kFdWeights, rng_a);
  const UpdateDiagnostics b = team_only.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, kFdWeights, rng_b);
  const double weight_sum = kFdWeights[0] + kFdWeights[1] + kFdWeights[2];
  double hand = 0;
  for (int j = 0; j < kFdAgents; ++j) {
    Vector<double> target_max;
    Matrix<double> argmax;
    ExactTargetMax(team[j], batch.next_observations[j], &target_max, &argmax);
    MlpWorkspace<double> ws;
    Matrix<double> phi;
    Vector<double> q;
    team[j].prediction.Values(batch.observations[j], batch.actions[j], &ws, &phi, &q);
    for (int i = 0; i < 9; ++i) {
      const double y = batch.rewards[i] / weight_sum + 0.99 * (1 - batch.terminals[i]) * target_max[i];
      hand += share.share_loss_weight * (y - q[i]) * (y - q[i]) / 9;
    }
  }
  EXPECT_NEAR(a.share_loss, hand, 1e-12);
  EXPECT_NEAR(a.loss, b.loss + hand, 1e-12);
  EXPECT_EQ(b.share_loss, 0);
}

// IQF's loss is already each agent's own: the share term is RQF's and SUM's only.
TEST(TdStabilisersTest, TheShareLossLeavesIqfUnchanged) {
  auto team = SmallTeam<double>(kFdAgents, 83);
  const JointBatch<double> batch = RandomBatch<double>(kFdAgents, 4, 9, 84);
  UpdateOptions share = ExactMaximizerOptions();
  share.share_loss_weight = 2;
  TdUpdater<double> with_share(share, nullptr), plain(ExactMaximizerOptions(), nullptr);
  Rng rng_a(8), rng_b(8);
  const UpdateDiagnostics a = with_share.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng_a);
  const UpdateDiagnostics b = plain.ComputeLossAndGradients(UpdateRule::kIndependent, team, batch, {}, rng_b);
  EXPECT_EQ(a.loss, b.loss);
  for (int j = 0; j < kFdAgents; ++j) EXPECT_EQ(with_share.gradient(j), plain.gradient(j));
}

TEST(TdStabilisersTest, AnAgentWithZeroTeamWeightHasNoShareLoss) {
  auto team = SmallTeam<double>(kFdAgents, 85);
  const JointBatch<double> batch = RandomBatch<double>(kFdAgents, 4, 9, 86);
  const std::vector<double> weights = {0.0, 1.0, 3.0};
  UpdateOptions share = ExactMaximizerOptions();
  share.share_loss_weight = 1;
  TdUpdater<double> updater(share, nullptr);
  Rng rng(9);
  const UpdateDiagnostics diag = updater.ComputeLossAndGradients(UpdateRule::kRelational, team, batch, weights, rng);
  EXPECT_GT(diag.share_loss, 0);
  EXPECT_EQ(updater.gradient(0).squaredNorm(), 0);
}

TEST(TdStabilisersTest, TwinMinBootstrapsFromTheSmallerOfTheTwoTargetMaxima) {
  const int agents = 2;
  const auto team = SmallTeam<double>(agents, 61);
  const auto twin = SmallTeam<double>(agents, 62);  // other weights: the two maxima differ
  const JointBatch<double> batch = RandomBatch<double>(agents, 4, 16, 63);
  const std::vector<double> weights = {1.0, 0.5};
  UpdateOptions options = ExactMaximizerOptions();
  options.target = BootstrapTarget::kTwinMin;
  TdUpdater<double> updater(options, nullptr);
  Rng rng(6);
  const UpdateDiagnostics d =
      updater.ComputeTwinLossAndGradients(UpdateRule::kRelational, team, twin, batch, weights, rng);
  // By hand: V_j = min(max Q_j^target, max Q_j^twin target) per sample; one y for both teams.
  const int b = batch.batch_size();
  Vector<double> bootstrap = Vector<double>::Zero(b), q_team = Vector<double>::Zero(b), q_twin = Vector<double>::Zero(b);
  int first_smaller = 0, second_smaller = 0;
  for (int j = 0; j < agents; ++j) {
    Vector<double> max1, max2, q1, q2;
    ExactTargetMax(team[j], batch.next_observations[j], &max1, nullptr);
    ExactTargetMax(twin[j], batch.next_observations[j], &max2, nullptr);
    const Vector<double> v = max1.cwiseMin(max2);
    EXPECT_NEAR(d.agent_mean_target_max[j], v.mean(), 1e-12) << "agent " << j;
    for (int i = 0; i < b; ++i) (max1[i] < max2[i] ? first_smaller : second_smaller) += 1;
    MlpWorkspace<double> ws;
    Matrix<double> phi;
    team[j].prediction.Values(batch.observations[j], batch.actions[j], &ws, &phi, &q1);
    twin[j].prediction.Values(batch.observations[j], batch.actions[j], &ws, &phi, &q2);
    bootstrap += weights[j] * v;
    q_team += weights[j] * q1;
    q_twin += weights[j] * q2;
  }
  EXPECT_GT(first_smaller, 0);  // the min takes from both networks in this case
  EXPECT_GT(second_smaller, 0);
  const Vector<double> y = batch.rewards + options.gamma * (Vector<double>::Ones(b) - batch.terminals).cwiseProduct(bootstrap);
  EXPECT_NEAR(d.loss, (y - q_team).squaredNorm() / b, 1e-10);
  EXPECT_NEAR(d.twin_loss, (y - q_twin).squaredNorm() / b, 1e-10);
  EXPECT_GT(updater.twin_gradient(0).norm(), 0.0);
}

TEST(TdStabilisersTest, TwinMinTrainsBothNetworksAndSoftUpdatesBothTargets) {
  auto team = SmallTeam<float>(2, 71);
  auto twin = SmallTeam<float>(2, 72);
  const JointBatch<float> batch = RandomBatch<float>(2, 4, 32, 73);
  UpdateOptions options;
  options.target = BootstrapTarget::kTwinMin;
  TdUpdater<float> updater(options, nullptr);
  const Vector<float> team_before = team[1].prediction.network().parameters();
  const Vector<float> twin_before = twin[1].prediction.network().parameters();
  const Vector<float> twin_target_before = twin[1].target.network().parameters();
  Rng rng(7);
  updater.IndependentUpdate(team, batch, rng, &twin);
  EXPECT_NE(team[1].prediction.network().parameters(), team_before);
  EXPECT_NE(twin[1].prediction.network().parameters(), twin_before);
  const Vector<float> expected_target =
      0.01f * twin[1].prediction.network().parameters() + 0.99f * twin_target_before;
  EXPECT_LT((twin[1].target.network().parameters() - expected_target).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_EQ(twin[1].optimizer.step(), 1);
}

TEST(TdStabilisersTest, OptionsAreValidatedAgainstTheBasisAndTheMaximizer) {
  BasisSpec basis;
  UpdateOptions options;
  EXPECT_EQ(options.Validate(basis), "");
  options.loss = {TdLoss::kHuber, 0.0};
  EXPECT_EQ(options.Validate(basis), "loss.huber_delta must be > 0, got 0.000000");
  options = ExactMaximizerOptions();
  options.target = BootstrapTarget::kTopFractionMean;
  EXPECT_EQ(options.Validate(basis), "target top_fraction_mean needs the random-search maximizer");
  options = UpdateOptions{};
  options.target = BootstrapTarget::kTopFractionMean;
  options.top_fraction = 1.5;
  EXPECT_EQ(options.Validate(basis), "top_fraction must be in (0, 1], got 1.500000");
  options = UpdateOptions{};
  options.reward_scale = 0;
  EXPECT_EQ(options.Validate(basis), "reward_scale must be > 0 and finite, got 0.000000");
}

}  // namespace
}  // namespace rqf
