#include "common/learning/mlp.h"

#include <cmath>

#include <gtest/gtest.h>

namespace rqf {
namespace {

// Loss = sum(output .* weights), so dLoss/dOutput = weights.
double WeightedSum(const Mlp<double>& mlp, const Matrix<double>& input, const Matrix<double>& weights) {
  MlpWorkspace<double> ws;
  mlp.Forward(input, &ws);
  return ws.output().cwiseProduct(weights).sum();
}

void ExpectGradientMatchesFiniteDifferences(Activation activation) {
  const MlpSpec spec{/*input_dim=*/5, /*hidden_sizes=*/{8, 7}, /*output_dim=*/4, activation};
  Mlp<double> mlp(spec);
  Rng rng(3);
  mlp.Initialize(rng);
  const Matrix<double> input = Matrix<double>::Random(5, 6);
  const Matrix<double> weights = Matrix<double>::Random(4, 6);

  MlpWorkspace<double> ws;
  mlp.Forward(input, &ws);
  Vector<double> gradient;
  mlp.Backward(input, weights, &ws, &gradient);
  ASSERT_EQ(gradient.size(), spec.num_parameters());

  const double h = 1e-6;
  for (int64_t p = 0; p < mlp.num_parameters(); ++p) {
    const double saved = mlp.parameters()[p];
    mlp.parameters()[p] = saved + h;
    const double up = WeightedSum(mlp, input, weights);
    mlp.parameters()[p] = saved - h;
    const double down = WeightedSum(mlp, input, weights);
    mlp.parameters()[p] = saved;
    const double numeric = (up - down) / (2 * h);
    EXPECT_NEAR(gradient[p], numeric, 1e-7 * std::max(1.0, std::abs(numeric))) << "parameter " << p;
  }
}

TEST(MlpTest, TanhGradientMatchesFiniteDifferences) { ExpectGradientMatchesFiniteDifferences(Activation::kTanh); }

TEST(MlpTest, ReluGradientMatchesFiniteDifferences) { ExpectGradientMatchesFiniteDifferences(Activation::kRelu); }

// Batches larger than one column block (128) are processed block by block; the result must not depend
// on that: the gradient of a sum over samples is the sum of the sub-batches' gradients.
TEST(MlpTest, ABatchSpanningSeveralColumnBlocksGivesTheSameOutputsAndGradient) {
  const MlpSpec spec{/*input_dim=*/5, /*hidden_sizes=*/{9, 7}, /*output_dim=*/3, Activation::kTanh};
  Mlp<double> mlp(spec);
  Rng rng(4);
  mlp.Initialize(rng);
  const Matrix<double> input = Matrix<double>::Random(5, 300);
  const Matrix<double> d_output = Matrix<double>::Random(3, 300);
  MlpWorkspace<double> ws;
  mlp.Forward(input, &ws);
  const Matrix<double> output = ws.output();
  Vector<double> whole;
  mlp.Backward(input, d_output, &ws, &whole);

  Vector<double> sum = Vector<double>::Zero(whole.size()), part;
  for (int begin = 0; begin < 300; begin += 100) {
    MlpWorkspace<double> part_ws;
    mlp.Forward(input.middleCols(begin, 100), &part_ws);
    EXPECT_LT((part_ws.output() - output.middleCols(begin, 100)).cwiseAbs().maxCoeff(), 1e-12);
    mlp.Backward(input.middleCols(begin, 100), d_output.middleCols(begin, 100), &part_ws, &part);
    sum += part;
  }
  EXPECT_LT((whole - sum).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(MlpTest, ParametersLiveInOneBufferLayerByLayer) {
  const MlpSpec spec{42, {256, 256, 256}, 6, Activation::kTanh};
  Mlp<float> mlp(spec);
  EXPECT_EQ(mlp.num_parameters(), 42 * 256 + 256 + 2 * (256 * 256 + 256) + 256 * 6 + 6);
  EXPECT_EQ(mlp.weight_offset(0), 0);
  EXPECT_EQ(mlp.bias_offset(0), 42 * 256);
  EXPECT_EQ(mlp.weight_offset(1), 42 * 256 + 256);
}

TEST(MlpTest, ForwardOfOneLayerIsAnAffineMap) {
  Mlp<double> mlp({/*input_dim=*/2, /*hidden_sizes=*/{}, /*output_dim=*/1, Activation::kTanh});
  // W = [2, -1] (column-major 1x2), b = 0.5.
  mlp.parameters() << 2.0, -1.0, 0.5;
  Matrix<double> input(2, 2);
  input << 1.0, 0.0,
      3.0, -2.0;
  MlpWorkspace<double> ws;
  mlp.Forward(input, &ws);
  EXPECT_DOUBLE_EQ(ws.output()(0, 0), 2.0 - 3.0 + 0.5);
  EXPECT_DOUBLE_EQ(ws.output()(0, 1), 0.0 + 2.0 + 0.5);
}

TEST(MlpTest, InitializationIsUniformWithinOneOverSqrtFanIn) {
  Mlp<float> mlp({16, {32}, 3, Activation::kTanh});
  Rng rng(1);
  mlp.Initialize(rng);
  const float bound0 = 1.0f / 4.0f;  // fan-in 16
  for (int64_t p = 0; p < mlp.weight_offset(1); ++p) EXPECT_LE(std::abs(mlp.parameters()[p]), bound0);
  EXPECT_GT(mlp.parameters().cwiseAbs().maxCoeff(), 0.0f);
}

TEST(MlpTest, InvalidSpecNamesTheField) {
  EXPECT_NE(MlpSpec({0, {4}, 2, Activation::kTanh}).Validate().find("input_dim"), std::string::npos);
  EXPECT_NE(MlpSpec({3, {4, 0}, 2, Activation::kTanh}).Validate().find("hidden_sizes[1]"), std::string::npos);
}

}  // namespace
}  // namespace rqf
