#include "actor/acting_policy.h"

#include <cmath>

#include <gtest/gtest.h>

namespace rqf {
namespace {

QFunctionalSpec SmallSpec() {
  QFunctionalSpec spec;
  spec.observation_dim = 6;
  spec.hidden_sizes = {16};
  return spec;
}

// Sets agent j's network so that its coefficients are constant: Q_j(a) = -(a1 - x)^2 - (a2 - y)^2.
void MakeBowl(ActingPolicy& policy, int j, double x, double y) {
  Mlp<float>& net = policy.agent(j).network();
  net.parameters().setZero();
  // Output layer bias = coefficients [1, a2, a2^2, a1, a1 a2, a1^2].
  float* bias = net.parameters().data() + net.bias_offset(net.spec().num_layers() - 1);
  const float c[6] = {float(-x * x - y * y), float(2 * y), -1.0f, float(2 * x), 0.0f, -1.0f};
  std::copy(c, c + 6, bias);
}

TEST(ActingPolicyTest, GreedyActionIsEachAgentsOwnMaximiser) {
  ActingPolicy policy(3, SmallSpec(), {MaximizerMethod::kExactQuadratic});
  MakeBowl(policy, 0, 0.5, -0.2);
  MakeBowl(policy, 1, -0.7, 0.1);
  MakeBowl(policy, 2, 2.0, 0.3);  // peak outside the box: the greedy action sits on the edge a1 = 1
  Matrix<float> obs = Matrix<float>::Random(6, 3), actions;
  Rng rng(1);
  policy.Greedy(obs, rng, &actions);
  EXPECT_NEAR(actions(0, 0), 0.5, 1e-5);
  EXPECT_NEAR(actions(1, 0), -0.2, 1e-5);
  EXPECT_NEAR(actions(0, 1), -0.7, 1e-5);
  EXPECT_NEAR(actions(0, 2), 1.0, 1e-5);
  EXPECT_NEAR(actions(1, 2), 0.3, 1e-5);
}

TEST(ActingPolicyTest, RandomSearchGreedyComesCloseToTheMaximiser) {
  ActingPolicy policy(2, SmallSpec(), {MaximizerMethod::kRandomSearch, 1000});
  MakeBowl(policy, 0, 0.5, -0.2);
  MakeBowl(policy, 1, -0.7, 0.1);
  Matrix<float> obs = Matrix<float>::Random(6, 2), actions;
  Rng rng(2);
  policy.Greedy(obs, rng, &actions);
  EXPECT_LT(std::hypot(actions(0, 0) - 0.5, actions(1, 0) + 0.2), 0.2);
  EXPECT_LT(std::hypot(actions(0, 1) + 0.7, actions(1, 1) - 0.1), 0.2);
}

TEST(ActingPolicyTest, GaussianNoiseHasTheConfiguredSpread) {
  ActingPolicy policy(1, SmallSpec(), {MaximizerMethod::kExactQuadratic});
  MakeBowl(policy, 0, 0.1, -0.1);
  Matrix<float> obs = Matrix<float>::Zero(6, 1), actions;
  Rng rng(3);
  double sum = 0, sum2 = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    policy.Act(obs, {/*epsilon=*/0.0, /*gaussian_sigma=*/0.1}, rng, &actions);
    const double e = actions(0, 0) - 0.1;
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.1, 0.01);
}

TEST(ActingPolicyTest, EpsilonOneActsUniformlyAtRandomWithinTheBox) {
  ActingPolicy policy(2, SmallSpec(), {MaximizerMethod::kExactQuadratic});
  MakeBowl(policy, 0, 0.9, 0.9);
  MakeBowl(policy, 1, 0.9, 0.9);
  Matrix<float> obs = Matrix<float>::Zero(6, 2), actions;
  Rng rng(4);
  double sum = 0;
  int below_zero = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    policy.Act(obs, {/*epsilon=*/1.0, /*gaussian_sigma=*/0.1}, rng, &actions);
    ASSERT_LE(actions.cwiseAbs().maxCoeff(), 1.0f);
    sum += actions(0, 1);
    below_zero += actions(1, 0) < 0;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.05);        // the greedy action would be 0.9
  EXPECT_NEAR(double(below_zero) / n, 0.5, 0.05);
}

TEST(ActingPolicyTest, RejectsWeightsOfTheWrongSize) {
  ActingPolicy policy(2, SmallSpec(), {});
  std::vector<float> wrong(policy.parameters_per_agent() + 1, 0.0f);
  EXPECT_FALSE(policy.SetWeights(0, wrong));
  std::vector<float> right(policy.parameters_per_agent(), 0.5f);
  EXPECT_TRUE(policy.SetWeights(1, right));
  EXPECT_FALSE(policy.SetWeights(2, right));
  EXPECT_EQ(policy.agent(1).network().parameters()[0], 0.5f);
}

}  // namespace
}  // namespace rqf

namespace rqf {
namespace {

TEST(ActingPolicyTest, OneCallOverManyEnvironmentsEqualsOneCallPerEnvironment) {
  QFunctionalSpec spec = SmallSpec();
  ActingPolicy policy(3, spec, {MaximizerMethod::kExactQuadratic});
  Rng init(8);
  for (int j = 0; j < 3; ++j) policy.agent(j).network().Initialize(init);
  const int envs = 5;
  Matrix<float> obs = Matrix<float>::Random(6, 3 * envs), batched, single;
  Rng rng(9);
  policy.Greedy(obs, rng, &batched);
  ASSERT_EQ(batched.cols(), 3 * envs);
  for (int e = 0; e < envs; ++e) {
    policy.Greedy(obs.middleCols(e * 3, 3), rng, &single);
    EXPECT_TRUE(batched.middleCols(e * 3, 3).isApprox(single, 1e-5f)) << "environment " << e;
  }
}

}  // namespace
}  // namespace rqf
