#include "common/learning/observation_normalizer.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/rng.h"

namespace rqf {
namespace {

constexpr int kAgents = 2, kDim = 3;

// `count` joint observations (kDim x kAgents) with agent j's input i ~ N(mu_ij, sigma_ij^2), sigmas apart.
std::vector<Matrix<float>> Observations(int count, Rng& rng) {
  std::vector<Matrix<float>> joint(size_t(count), Matrix<float>(kDim, kAgents));
  for (Matrix<float>& x : joint) {
    for (int j = 0; j < kAgents; ++j) {
      for (int i = 0; i < kDim; ++i) x(i, j) = float(3.0 * (i - j) + (0.5 + i + 2 * j) * rng.Normal());
    }
  }
  return joint;
}

TEST(ObservationNormalizerTest, MeanAndInverseScaleAreThoseOfTheObservationsWithTheFloor) {
  Rng rng(1);
  const std::vector<Matrix<float>> joint = Observations(500, rng);
  ObservationNormalizer normalizer(kAgents, kDim);
  for (const Matrix<float>& x : joint) normalizer.Observe(x);

  for (int j = 0; j < kAgents; ++j) {
    for (int i = 0; i < kDim; ++i) {
      double sum = 0, square = 0;
      for (const Matrix<float>& x : joint) sum += x(i, j);
      const double mean = sum / double(joint.size());
      for (const Matrix<float>& x : joint) square += (x(i, j) - mean) * (x(i, j) - mean);
      const double variance = square / double(joint.size());
      EXPECT_NEAR(normalizer.Mean(j)[i], mean, 1e-5 * (1 + std::abs(mean)));
      EXPECT_NEAR(normalizer.InverseScale(j)[i], 1 / std::sqrt(variance + ObservationNormalizer::kVarianceFloor),
                  1e-5);
    }
  }
}

TEST(ObservationNormalizerTest, IsTheIdentityBeforeTwoObservations) {
  ObservationNormalizer normalizer(kAgents, kDim);
  Matrix<float> batch = Matrix<float>::Constant(kDim, 4, 7.5f);
  normalizer.Normalize(0, &batch);
  EXPECT_TRUE(batch.isApproxToConstant(7.5f));
  normalizer.Observe(Matrix<float>::Constant(kDim, kAgents, 2.0f));
  normalizer.Normalize(1, &batch);
  EXPECT_TRUE(batch.isApproxToConstant(7.5f));
}

TEST(ObservationNormalizerTest, MergingTwoHalvesGivesTheStatisticsOfTheWhole) {
  Rng rng(2);
  const std::vector<Matrix<float>> joint = Observations(301, rng);
  ObservationNormalizer whole(kAgents, kDim), first(kAgents, kDim), second(kAgents, kDim);
  for (size_t t = 0; t < joint.size(); ++t) {
    whole.Observe(joint[t]);
    (t < 120 ? first : second).Observe(joint[t]);
  }
  first.Merge(second);
  for (int j = 0; j < kAgents; ++j) {
    EXPECT_EQ(first.statistics(j).count, 301);
    for (int i = 0; i < kDim; ++i) {
      EXPECT_NEAR(first.statistics(j).mean[i], whole.statistics(j).mean[i], 1e-9);
      EXPECT_NEAR(first.statistics(j).m2[i], whole.statistics(j).m2[i], 1e-6 * whole.statistics(j).m2[i]);
    }
  }
}

TEST(ObservationNormalizerTest, FoldedNetworkActsOnRawObservationsAsTheTrainedOneOnNormalisedOnes) {
  Rng rng(3);
  ObservationNormalizer normalizer(kAgents, kDim);
  for (const Matrix<float>& x : Observations(200, rng)) normalizer.Observe(x);
  const MlpSpec spec{/*input_dim=*/kDim, /*hidden_sizes=*/{16, 8}, /*output_dim=*/5, Activation::kTanh};
  Mlp<float> trained(spec);
  trained.Initialize(rng);
  Mlp<float> folded(spec);
  const int agent = 1;
  const std::vector<float> policy = normalizer.FoldIntoFirstLayer(
      agent, spec, std::span<const float>(trained.parameters().data(), size_t(trained.num_parameters())));
  folded.parameters() = Eigen::Map<const Vector<float>>(policy.data(), Eigen::Index(policy.size()));

  Matrix<float> raw(kDim, 32);
  for (int c = 0; c < raw.cols(); ++c) {
    for (int i = 0; i < kDim; ++i) raw(i, c) = float(3.0 * (i - agent) + 4 * rng.Normal());
  }
  Matrix<float> normalised = raw;
  normalizer.Normalize(agent, &normalised);
  MlpWorkspace<float> on_normalised, on_raw;
  trained.Forward(normalised, &on_normalised);
  folded.Forward(raw, &on_raw);
  EXPECT_LT((on_raw.output() - on_normalised.output()).cwiseAbs().maxCoeff(), 1e-5f);
  // Only the first layer changes.
  const int64_t second_layer = trained.weight_offset(1);
  EXPECT_EQ(folded.parameters().tail(spec.num_parameters() - second_layer),
            trained.parameters().tail(spec.num_parameters() - second_layer));
}

TEST(ObservationNormalizerTest, RefusesStatisticsOfTheWrongShapeOrNonFinite) {
  ObservationNormalizer normalizer(kAgents, kDim);
  EXPECT_EQ(normalizer.SetStatistics(0, {.count = 5, .mean = {1, 2}, .m2 = {1, 1}}),
            "mean and m2 of 2 and 2 inputs, expected 3");
  EXPECT_NE(normalizer.SetStatistics(0, {.count = 5, .mean = {1, 2, NAN}, .m2 = {1, 1, 1}}), "");
  EXPECT_NE(normalizer.SetStatistics(0, {.count = 5, .mean = {1, 2, 3}, .m2 = {1, -1, 1}}), "");
  EXPECT_EQ(normalizer.SetStatistics(1, {.count = 5, .mean = {1, 2, 3}, .m2 = {4, 4, 4}}), "");
  EXPECT_FLOAT_EQ(normalizer.Mean(1)[2], 3.0f);
  EXPECT_FLOAT_EQ(normalizer.InverseScale(1)[0], float(1 / std::sqrt(0.8 + 0.01)));
}

}  // namespace
}  // namespace rqf
