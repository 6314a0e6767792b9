// The bf16 pass of an Mlp<float> (MlpWorkspace::precision = MatmulPrecision::kBf16): the products of the
// hidden-to-hidden layers (l = 1 .. L-2; the paper's two 256 x 256 layers, ~92% of an update's
// multiply-adds) take bf16 operands through oneDNN (common/learning/bf16_matmul.h), with fp32 accumulation
// into fp32 results: their forward z = W a, their input gradient W^T delta and their weight gradient
// delta a^T. Everything else is fp32 as in the fp32 pass: the parameters (the master weights), the first
// layer (input -> hidden) and the output layer (hidden -> K coefficients), the biases, the activation and
// its derivative (from the fp32 activation: tanh' = 1 - a^2 from a bf16 `a` near +-1 would be noise), and
// every gradient that leaves Backward.
//
// The bf16 layers' bias and activation run in the product's kernel, on its fp32 accumulators.
// Rounding to bf16 happens once per pass: W_l when Forward starts (Backward reuses it, so its weights are
// those of the Forward before it), each activation and each delta as it is produced, while it is in cache.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/learning/bf16_matmul.h"
#include "common/learning/mlp.h"

namespace rqf {

// One network's bf16 buffers and primitives for one batch size B; layers[l] is empty unless l is a
// hidden-to-hidden layer.
struct Bf16Pass {
  struct Layer {
    std::vector<uint16_t> weight;  // (out x in), W_l rounded
    std::vector<uint16_t> input;   // (in x B), the activation that feeds layer l
    std::vector<uint16_t> delta;   // (out x B), dLoss/dz_l
    std::unique_ptr<Bf16Matmul> forward;          // z (out x B) = W a
    std::unique_ptr<Bf16Matmul> input_gradient;   // (in x B) = W^T delta
    std::unique_ptr<Bf16Matmul> weight_gradient;  // (out x in) = delta a^T
  };
  Eigen::Index batch = -1;
  std::vector<Layer> layers;
};

// True iff layer l of `spec` multiplies with bf16 operands in the bf16 pass.
bool IsBf16Layer(const MlpSpec& spec, int l);

// Mlp<float>::Forward and Backward with ws->precision == kBf16 (same contracts). The first call of a
// batch size creates its primitives in ws->bf16.
void Bf16Forward(const Mlp<float>& mlp, const MatrixRef<float>& input, MlpWorkspace<float>* ws);
void Bf16Backward(const Mlp<float>& mlp, const MatrixRef<float>& input, const MatrixRef<float>& d_output,
                  MlpWorkspace<float>* ws, Vector<float>* gradient);

}  // namespace rqf
