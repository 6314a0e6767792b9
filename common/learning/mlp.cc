#include "common/learning/mlp.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <type_traits>

#include <spdlog/spdlog.h>

#include "common/blas_threads.h"
#include "common/learning/mlp_bf16.h"

namespace rqf {

const char* ActivationName(Activation activation) {
  switch (activation) {
    case Activation::kTanh:
      return "tanh";
    case Activation::kRelu:
      return "relu";
  }
  return "unknown";
}

int64_t MlpSpec::num_parameters() const {
  int64_t n = 0;
  for (int l = 0; l < num_layers(); ++l) n += int64_t(layer_output(l)) * (layer_input(l) + 1);
  return n;
}

int64_t MlpSpec::forward_macs() const {
  int64_t n = 0;
  for (int l = 0; l < num_layers(); ++l) n += int64_t(layer_output(l)) * layer_input(l);
  return n;
}

std::string MlpSpec::Validate() const {
  if (input_dim < 1) return "network.input_dim must be >= 1, got " + std::to_string(input_dim);
  if (output_dim < 1) return "network.output_dim must be >= 1, got " + std::to_string(output_dim);
  for (size_t i = 0; i < hidden_sizes.size(); ++i) {
    if (hidden_sizes[i] < 1) {
      return "network.hidden_sizes[" + std::to_string(i) + "] must be >= 1, got " + std::to_string(hidden_sizes[i]);
    }
  }
  return "";
}

template <typename Scalar>
Mlp<Scalar>::Mlp(const MlpSpec& spec) : spec_(spec) {
  UseSingleThreadedBlas();
  if (const std::string error = spec.Validate(); !error.empty()) {
    spdlog::critical("invalid MlpSpec: {}", error);
    std::abort();
  }
  int64_t offset = 0;
  for (int l = 0; l < spec_.num_layers(); ++l) {
    offsets_.push_back(offset);
    offset += int64_t(spec_.layer_output(l)) * (spec_.layer_input(l) + 1);
  }
  parameters_ = Vector<Scalar>::Zero(offset);
}

template <typename Scalar>
void Mlp<Scalar>::Initialize(Rng& rng) {
  for (int l = 0; l < spec_.num_layers(); ++l) {
    const double bound = 1.0 / std::sqrt(double(spec_.layer_input(l)));
    const int64_t begin = weight_offset(l);
    const int64_t end = bias_offset(l) + spec_.layer_output(l);
    for (int64_t i = begin; i < end; ++i) parameters_[i] = Scalar(rng.Uniform(-bound, bound));
  }
}

// Batches run through the network in blocks of columns: each block's matrix products have small packed
// panels that stay in L2, and Eigen allocates no large scratch buffers per product. Measured here on the
// paper's 256 x 256 layers with batch 512, one product over the whole batch ran 3x slower than four
// blocks of 128 (docs/BENCHMARKS.md).
constexpr Eigen::Index kColumnBlock = 128;

// The bf16 pass exists for float networks only: true iff `ws` asks for it (dies for a double network).
template <typename Scalar>
bool UsesBf16(const MlpWorkspace<Scalar>& ws) {
  if (ws.precision != MatmulPrecision::kBf16) return false;
  if constexpr (!std::is_same_v<Scalar, float>) {
    spdlog::critical("Mlp: bf16 matrix products are for float networks");
    std::abort();
  }
  return true;
}

template <typename Scalar>
void Mlp<Scalar>::Forward(const MatrixRef<Scalar>& input, MlpWorkspace<Scalar>* ws) const {
  if constexpr (std::is_same_v<Scalar, float>) {
    if (UsesBf16(*ws)) return Bf16Forward(*this, input, ws);
  } else {
    UsesBf16(*ws);
  }
  const int layers = spec_.num_layers();
  const Eigen::Index batch = input.cols();
  ws->activations.resize(layers);
  for (int l = 0; l < layers; ++l) ws->activations[l].resize(spec_.layer_output(l), batch);
  for (Eigen::Index begin = 0; begin < batch; begin += kColumnBlock) {
    const Eigen::Index n = std::min(kColumnBlock, batch - begin);
    for (int l = 0; l < layers; ++l) {
      auto out = ws->activations[l].middleCols(begin, n);
      if (l == 0) {
        out.noalias() = weight(0) * input.middleCols(begin, n);
      } else {
        out.noalias() = weight(l) * ws->activations[l - 1].middleCols(begin, n);
      }
      out.colwise() += bias(l);
      if (l + 1 < layers) {
        if (spec_.activation == Activation::kTanh) {
          out.array() = out.array().tanh();
        } else {
          out.array() = out.array().max(Scalar(0));
        }
      }
    }
  }
}

template <typename Scalar>
void Mlp<Scalar>::Backward(const MatrixRef<Scalar>& input, const MatrixRef<Scalar>& d_output,
                           MlpWorkspace<Scalar>* ws, Vector<Scalar>* gradient) const {
  if constexpr (std::is_same_v<Scalar, float>) {
    if (UsesBf16(*ws)) return Bf16Backward(*this, input, d_output, ws, gradient);
  } else {
    UsesBf16(*ws);
  }
  const int layers = spec_.num_layers();
  const Eigen::Index batch = input.cols();
  gradient->resize(parameters_.size());
  // Two buffers of the widest layer's height, used through topRows() views, so that no layer resizes
  // (and reallocates) them.
  Eigen::Index width = spec_.output_dim;
  for (int h : spec_.hidden_sizes) width = std::max<Eigen::Index>(width, h);
  const Eigen::Index block = std::min(kColumnBlock, batch);
  ws->delta.resize(width, block);
  ws->delta_next.resize(width, block);
  for (Eigen::Index begin = 0; begin < batch; begin += kColumnBlock) {
    const Eigen::Index n = std::min(kColumnBlock, batch - begin);
    const bool first_block = begin == 0;
    Matrix<Scalar>* delta = &ws->delta;
    Matrix<Scalar>* delta_next = &ws->delta_next;
    // The output layer is linear: dL/dz_{L-1} = dL/dy.
    delta->topLeftCorner(spec_.output_dim, n) = d_output.middleCols(begin, n);
    for (int l = layers - 1; l >= 0; --l) {
      const auto d = delta->topLeftCorner(spec_.layer_output(l), n);  // dL/dz_l of this block
      Map grad_w(gradient->data() + weight_offset(l), spec_.layer_output(l), spec_.layer_input(l));
      Eigen::Map<Vector<Scalar>> grad_b(gradient->data() + bias_offset(l), spec_.layer_output(l));
      const auto layer_input =
          l == 0 ? input.middleCols(begin, n) : MatrixRef<Scalar>(ws->activations[l - 1].middleCols(begin, n));
      if (first_block) {
        grad_w.noalias() = d * layer_input.transpose();
        grad_b.noalias() = d.rowwise().sum();
      } else {
        grad_w.noalias() += d * layer_input.transpose();
        grad_b.noalias() += d.rowwise().sum();
      }
      if (l == 0) break;  // no gradient w.r.t. the input is needed
      auto d_prev = delta_next->topLeftCorner(spec_.layer_input(l), n);
      d_prev.noalias() = weight(l).transpose() * d;
      const auto a = layer_input.array();  // the activation that fed layer l
      if (spec_.activation == Activation::kTanh) {
        d_prev.array() *= (Scalar(1) - a.square());
      } else {
        d_prev.array() *= (a > Scalar(0)).template cast<Scalar>();
      }
      std::swap(delta, delta_next);
    }
  }
}

template class Mlp<float>;
template class Mlp<double>;

}  // namespace rqf
