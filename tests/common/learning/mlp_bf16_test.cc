#include "common/learning/mlp_bf16.h"

#include <gtest/gtest.h>

#include "common/learning/mlp.h"

namespace rqf {
namespace {

#define SKIP_WITHOUT_BF16()                                                       \
  do {                                                                            \
    if (const std::string reason = Bf16MatmulUnsupportedReason(); !reason.empty()) \
      GTEST_SKIP() << "no bf16 products on this CPU: " << reason;                 \
  } while (0)

// ||x - y|| / ||y||.
double RelativeError(const Matrix<float>& x, const Matrix<float>& y) {
  return double((x - y).norm()) / double(y.norm());
}

struct Pass {
  Matrix<float> output;
  Vector<float> gradient;
};

Pass ForwardBackward(const Mlp<float>& mlp, const Matrix<float>& input, const Matrix<float>& d_output,
                     MatmulPrecision precision, MlpWorkspace<float>* ws) {
  ws->precision = precision;
  mlp.Forward(input, ws);
  Pass pass{ws->output(), {}};
  mlp.Backward(input, d_output, ws, &pass.gradient);
  return pass;
}

// The paper's network, bf16 against fp32 on the same weights and data: the outputs and every layer's
// gradient within bf16's precision (8 mantissa bits: a relative rounding error of 2^-9 per operand,
// averaged down over 256-term sums). ReLU's derivative is a step: a pre-activation near 0 that bf16 moves
// across it switches a whole gradient term, so its tolerance is wider.
void ExpectBf16MatchesFp32(Activation activation, int batch) {
  SKIP_WITHOUT_BF16();
  const MlpSpec spec{/*input_dim=*/42, /*hidden_sizes=*/{256, 256, 256}, /*output_dim=*/6, activation};
  Mlp<float> mlp(spec);
  Rng rng(5);
  mlp.Initialize(rng);
  const Matrix<float> input = Matrix<float>::Random(42, batch);
  const Matrix<float> d_output = Matrix<float>::Random(6, batch);
  MlpWorkspace<float> fp32_ws, bf16_ws;
  const Pass fp32 = ForwardBackward(mlp, input, d_output, MatmulPrecision::kFp32, &fp32_ws);
  const Pass bf16 = ForwardBackward(mlp, input, d_output, MatmulPrecision::kBf16, &bf16_ws);
  const double tolerance = activation == Activation::kTanh ? 1e-2 : 1e-1;
  EXPECT_LT(RelativeError(bf16.output, fp32.output), 1e-2);
  EXPECT_GT(RelativeError(bf16.output, fp32.output), 0.0) << "the bf16 pass did not run";
  for (int l = 0; l < spec.num_layers(); ++l) {
    const int64_t w = mlp.weight_offset(l), b = mlp.bias_offset(l), end = b + spec.layer_output(l);
    EXPECT_LT(RelativeError(bf16.gradient.segment(w, b - w), fp32.gradient.segment(w, b - w)), tolerance) << "W_" << l;
    EXPECT_LT(RelativeError(bf16.gradient.segment(b, end - b), fp32.gradient.segment(b, end - b)), tolerance) << "b_" << l;
  }
  // Only the two 256 x 256 layers are bf16.
  EXPECT_TRUE(IsBf16Layer(spec, 1) && IsBf16Layer(spec, 2) && !IsBf16Layer(spec, 0) && !IsBf16Layer(spec, 3));
}

TEST(MlpBf16Test, TanhNetworkMatchesFp32WithinBf16Precision) { ExpectBf16MatchesFp32(Activation::kTanh, 512); }

TEST(MlpBf16Test, ReluNetworkMatchesFp32WithinBf16Precision) { ExpectBf16MatchesFp32(Activation::kRelu, 512); }

TEST(MlpBf16Test, ABatchThatIsNoMultipleOfTheBlocksMatchesFp32) { ExpectBf16MatchesFp32(Activation::kTanh, 77); }

// A workspace reused for another batch size makes that size's primitives and still matches fp32.
TEST(MlpBf16Test, AWorkspaceReusedForAnotherBatchSizeStillMatchesFp32) {
  SKIP_WITHOUT_BF16();
  const MlpSpec spec{/*input_dim=*/10, /*hidden_sizes=*/{64, 48}, /*output_dim=*/6, Activation::kTanh};
  Mlp<float> mlp(spec);
  Rng rng(6);
  mlp.Initialize(rng);
  MlpWorkspace<float> bf16_ws;
  for (int batch : {32, 200, 32}) {
    const Matrix<float> input = Matrix<float>::Random(10, batch);
    const Matrix<float> d_output = Matrix<float>::Random(6, batch);
    MlpWorkspace<float> fp32_ws;
    const Pass fp32 = ForwardBackward(mlp, input, d_output, MatmulPrecision::kFp32, &fp32_ws);
    const Pass bf16 = ForwardBackward(mlp, input, d_output, MatmulPrecision::kBf16, &bf16_ws);
    EXPECT_LT(RelativeError(bf16.output, fp32.output), 1e-2) << "batch " << batch;
    EXPECT_LT(RelativeError(bf16.gradient, fp32.gradient), 1e-2) << "batch " << batch;
  }
}

TEST(MlpBf16Test, ANetworkWithoutHiddenToHiddenLayersIsExactlyFp32) {
  SKIP_WITHOUT_BF16();
  const MlpSpec spec{/*input_dim=*/10, /*hidden_sizes=*/{64}, /*output_dim=*/6, Activation::kTanh};
  Mlp<float> mlp(spec);
  Rng rng(7);
  mlp.Initialize(rng);
  const Matrix<float> input = Matrix<float>::Random(10, 40);
  const Matrix<float> d_output = Matrix<float>::Random(6, 40);
  MlpWorkspace<float> fp32_ws, bf16_ws;
  const Pass fp32 = ForwardBackward(mlp, input, d_output, MatmulPrecision::kFp32, &fp32_ws);
  const Pass bf16 = ForwardBackward(mlp, input, d_output, MatmulPrecision::kBf16, &bf16_ws);
  EXPECT_LT((bf16.output - fp32.output).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LT((bf16.gradient - fp32.gradient).cwiseAbs().maxCoeff(), 1e-5f);
}

}  // namespace
}  // namespace rqf
