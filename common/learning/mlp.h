// Mlp: a fully connected network on Eigen with batched forward and backward passes.
//
// All parameters live in ONE contiguous buffer so that weights can be published, checkpointed and
// soft-updated without re-layout. Layout, layer by layer l = 0..L-1:
//   W_l (out_l x in_l, column-major), then b_l (out_l).
// Hidden layers apply the activation; the output layer is linear.
// Batches are (features x batch), one column per sample.
//
// Thread safety: a const Mlp may be used from many threads, each with its own MlpWorkspace.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/eigen_types.h"
#include "common/learning/bf16_matmul.h"
#include "common/rng.h"

namespace rqf {

enum class Activation { kTanh, kRelu };

struct Bf16Pass;  // common/learning/mlp_bf16.h

const char* ActivationName(Activation activation);

struct MlpSpec {
  int input_dim = 0;
  std::vector<int> hidden_sizes;  // the paper: {256, 256, 256}
  int output_dim = 0;
  Activation activation = Activation::kTanh;

  int num_layers() const { return static_cast<int>(hidden_sizes.size()) + 1; }
  int layer_input(int l) const { return l == 0 ? input_dim : hidden_sizes[l - 1]; }
  int layer_output(int l) const { return l == num_layers() - 1 ? output_dim : hidden_sizes[l]; }
  // Total number of parameters (weights and biases of every layer).
  int64_t num_parameters() const;
  // Multiply-adds of one forward pass for one sample.
  int64_t forward_macs() const;
  // Empty if valid, else a message naming the bad field.
  std::string Validate() const;
};

// Per-thread scratch of one forward/backward pass; reused across calls so that steady-state updates
// allocate nothing.
template <typename Scalar>
struct MlpWorkspace {
  std::vector<Matrix<Scalar>> activations;  // activations[l]: (layer_output(l) x batch)
  Matrix<Scalar> delta;                     // (width x batch), the gradient w.r.t. a pre-activation
  Matrix<Scalar> delta_next;
  // kBf16 (Mlp<float> only): the hidden-to-hidden layers' products take bf16 operands
  // (common/learning/mlp_bf16.h); kFp32: every product is fp32.
  MatmulPrecision precision = MatmulPrecision::kFp32;
  // The bf16 pass's buffers and oneDNN primitives, made on first use. A copied workspace shares them: give
  // each thread a workspace of its own.
  std::shared_ptr<Bf16Pass> bf16;
  const Matrix<Scalar>& output() const { return activations.back(); }
};

template <typename Scalar>
class Mlp {
 public:
  // REQUIRES: spec.Validate() is empty (dies otherwise). Parameters start at zero; call Initialize.
  explicit Mlp(const MlpSpec& spec);

  const MlpSpec& spec() const { return spec_; }
  int64_t num_parameters() const { return parameters_.size(); }

  // PyTorch's default for nn.Linear: W, b ~ U(-1/sqrt(in), 1/sqrt(in)).
  void Initialize(Rng& rng);

  Vector<Scalar>& parameters() { return parameters_; }
  const Vector<Scalar>& parameters() const { return parameters_; }

  // Offsets of W_l and b_l in the parameter buffer.
  int64_t weight_offset(int l) const { return offsets_[l]; }
  int64_t bias_offset(int l) const { return offsets_[l] + int64_t(spec_.layer_output(l)) * spec_.layer_input(l); }

  // input: (input_dim x batch). Leaves every layer's activation in `ws`; ws->output() is
  // (output_dim x batch). ws->precision picks fp32 or bf16 products (common/learning/mlp_bf16.h).
  void Forward(const MatrixRef<Scalar>& input, MlpWorkspace<Scalar>* ws) const;

  // Backpropagates d_output = dLoss/dOutput (output_dim x batch) through the pass that `ws` holds
  // (REQUIRES: Forward(input, ws) was the last call on ws). Writes dLoss/dParameters into `gradient`
  // (num_parameters()), overwriting it.
  void Backward(const MatrixRef<Scalar>& input, const MatrixRef<Scalar>& d_output, MlpWorkspace<Scalar>* ws,
                Vector<Scalar>* gradient) const;

 private:
  using Map = Eigen::Map<Matrix<Scalar>>;
  using ConstMap = Eigen::Map<const Matrix<Scalar>>;
  using ConstVectorMap = Eigen::Map<const Vector<Scalar>>;

  ConstMap weight(int l) const {
    return ConstMap(parameters_.data() + weight_offset(l), spec_.layer_output(l), spec_.layer_input(l));
  }
  ConstVectorMap bias(int l) const {
    return ConstVectorMap(parameters_.data() + bias_offset(l), spec_.layer_output(l));
  }

  MlpSpec spec_;
  std::vector<int64_t> offsets_;  // start of layer l's block
  Vector<Scalar> parameters_;
};

extern template class Mlp<float>;
extern template class Mlp<double>;

}  // namespace rqf
