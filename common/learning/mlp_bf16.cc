#include "common/learning/mlp_bf16.h"

#include <algorithm>
#include <cstdlib>

#include <spdlog/spdlog.h>

namespace rqf {
namespace {

// The fp32 products of the bf16 pass (first and output layers) go column block by column block, as in the
// fp32 pass (common/learning/mlp.cc); the element-wise steps go in smaller blocks, so that a block's fp32
// values are still in L1 when they are rounded to bf16.
constexpr Eigen::Index kColumnBlock = 128;
constexpr Eigen::Index kElementBlock = 32;

using ConstMap = Eigen::Map<const Matrix<float>>;
using Map = Eigen::Map<Matrix<float>>;

ConstMap Weight(const Mlp<float>& mlp, int l) {
  const MlpSpec& spec = mlp.spec();
  return ConstMap(mlp.parameters().data() + mlp.weight_offset(l), spec.layer_output(l), spec.layer_input(l));
}

Eigen::Map<const Vector<float>> Bias(const Mlp<float>& mlp, int l) {
  return Eigen::Map<const Vector<float>>(mlp.parameters().data() + mlp.bias_offset(l), mlp.spec().layer_output(l));
}

Bf16Pass& PassFor(const MlpSpec& spec, Eigen::Index batch, MlpWorkspace<float>* ws) {
  if (!ws->bf16) ws->bf16 = std::make_shared<Bf16Pass>();
  Bf16Pass& pass = *ws->bf16;
  if (pass.batch == batch) return pass;
  pass.batch = batch;
  pass.layers.clear();
  pass.layers.resize(spec.num_layers());
  const int b = static_cast<int>(batch);
  for (int l = 0; l < spec.num_layers(); ++l) {
    if (!IsBf16Layer(spec, l)) continue;
    const int out = spec.layer_output(l), in = spec.layer_input(l);
    Bf16Pass::Layer& layer = pass.layers[l];
    layer.weight.resize(size_t(out) * in);
    layer.input.resize(size_t(in) * b);
    layer.delta.resize(size_t(out) * b);
    // The hidden-to-hidden layers are hidden: their bias and activation run in the product's kernel (in fp32).
    layer.forward = std::make_unique<Bf16Matmul>(
        out, in, b, /*transpose_a=*/false, /*transpose_b=*/false,
        spec.activation == Activation::kTanh ? Bf16Epilogue::kBiasTanh : Bf16Epilogue::kBiasRelu);
    layer.input_gradient = std::make_unique<Bf16Matmul>(in, out, b, /*transpose_a=*/true, /*transpose_b=*/false);
    layer.weight_gradient = std::make_unique<Bf16Matmul>(out, b, in, /*transpose_a=*/false, /*transpose_b=*/true);
  }
  return pass;
}

}  // namespace

bool IsBf16Layer(const MlpSpec& spec, int l) { return l > 0 && l + 1 < spec.num_layers(); }

void Bf16Forward(const Mlp<float>& mlp, const MatrixRef<float>& input, MlpWorkspace<float>* ws) {
  const MlpSpec& spec = mlp.spec();
  const int layers = spec.num_layers();
  const Eigen::Index batch = input.cols();
  Bf16Pass& pass = PassFor(spec, batch, ws);
  ws->activations.resize(layers);
  for (int l = 0; l < layers; ++l) ws->activations[l].resize(spec.layer_output(l), batch);
  for (int l = 0; l < layers; ++l) {
    Matrix<float>& out = ws->activations[l];  // (out x B)
    const bool bf16 = IsBf16Layer(spec, l);
    if (bf16) {
      Bf16Pass::Layer& layer = pass.layers[l];
      RoundToBf16(Weight(mlp, l).data(), layer.weight.data(), int64_t(layer.weight.size()));
      layer.forward->Run(layer.weight.data(), layer.input.data(), out.data(), Bias(mlp, l).data());
    } else {
      for (Eigen::Index begin = 0; begin < batch; begin += kColumnBlock) {
        const Eigen::Index n = std::min(kColumnBlock, batch - begin);
        const auto in = l == 0 ? input.middleCols(begin, n) : MatrixRef<float>(ws->activations[l - 1].middleCols(begin, n));
        out.middleCols(begin, n).noalias() = Weight(mlp, l) * in;
      }
    }
    const bool hidden = l + 1 < layers;
    const bool feeds_bf16 = hidden && IsBf16Layer(spec, l + 1);
    const auto bias = Bias(mlp, l);
    for (Eigen::Index begin = 0; begin < batch; begin += kElementBlock) {
      const Eigen::Index n = std::min(kElementBlock, batch - begin);
      auto block = out.middleCols(begin, n);
      if (!bf16) {  // a bf16 product has added the bias and applied the activation already
        block.colwise() += bias;
        if (hidden && spec.activation == Activation::kTanh) {
          block.array() = block.array().tanh();
        } else if (hidden) {
          block.array() = block.array().max(0.f);
        }
      }
      if (feeds_bf16) {
        RoundToBf16(block.data(), pass.layers[l + 1].input.data() + begin * out.rows(), int64_t(n * out.rows()));
      }
    }
  }
}

void Bf16Backward(const Mlp<float>& mlp, const MatrixRef<float>& input, const MatrixRef<float>& d_output,
                  MlpWorkspace<float>* ws, Vector<float>* gradient) {
  const MlpSpec& spec = mlp.spec();
  const int layers = spec.num_layers();
  const Eigen::Index batch = input.cols();
  if (!ws->bf16 || ws->bf16->batch != batch) {
    spdlog::critical("Mlp: a bf16 Backward needs the bf16 Forward of the same batch before it on the workspace");
    std::abort();
  }
  Bf16Pass& pass = *ws->bf16;
  gradient->resize(mlp.num_parameters());
  Eigen::Index width = spec.output_dim;
  for (int h : spec.hidden_sizes) width = std::max<Eigen::Index>(width, h);
  // Two buffers of the widest layer's height x B; layer l's delta is their first out_l x B, dense.
  ws->delta.resize(width, batch);
  ws->delta_next.resize(width, batch);
  float* delta = ws->delta.data();
  float* delta_next = ws->delta_next.data();
  Map(delta, spec.output_dim, batch) = d_output;  // the output layer is linear
  for (int l = layers - 1; l >= 0; --l) {
    const int out = spec.layer_output(l), in = spec.layer_input(l);
    const Map d(delta, out, batch);  // dL/dz_l
    Map grad_w(gradient->data() + mlp.weight_offset(l), out, in);
    Eigen::Map<Vector<float>> grad_b(gradient->data() + mlp.bias_offset(l), out);
    grad_b.noalias() = d.rowwise().sum();
    Map d_prev(delta_next, in, batch);
    if (IsBf16Layer(spec, l)) {
      Bf16Pass::Layer& layer = pass.layers[l];  // layer.delta was rounded when d was made, below
      layer.weight_gradient->Run(layer.delta.data(), layer.input.data(), grad_w.data());
      layer.input_gradient->Run(layer.weight.data(), layer.delta.data(), d_prev.data());
    } else {
      for (Eigen::Index begin = 0; begin < batch; begin += kColumnBlock) {
        const Eigen::Index n = std::min(kColumnBlock, batch - begin);
        const auto layer_input =
            l == 0 ? input.middleCols(begin, n) : MatrixRef<float>(ws->activations[l - 1].middleCols(begin, n));
        if (begin == 0) {
          grad_w.noalias() = d.middleCols(begin, n) * layer_input.transpose();
        } else {
          grad_w.noalias() += d.middleCols(begin, n) * layer_input.transpose();
        }
        if (l > 0) d_prev.middleCols(begin, n).noalias() = Weight(mlp, l).transpose() * d.middleCols(begin, n);
      }
    }
    if (l == 0) break;  // no gradient w.r.t. the input is needed
    const Matrix<float>& a = ws->activations[l - 1];  // the fp32 activation that fed layer l
    const bool to_bf16 = IsBf16Layer(spec, l - 1);
    for (Eigen::Index begin = 0; begin < batch; begin += kElementBlock) {
      const Eigen::Index n = std::min(kElementBlock, batch - begin);
      auto block = d_prev.middleCols(begin, n);
      const auto a_block = a.middleCols(begin, n).array();
      if (spec.activation == Activation::kTanh) {
        block.array() *= (1.f - a_block.square());
      } else {
        block.array() *= (a_block > 0.f).cast<float>();
      }
      if (to_bf16) RoundToBf16(block.data(), pass.layers[l - 1].delta.data() + begin * in, int64_t(n * in));
    }
    std::swap(delta, delta_next);
  }
}

}  // namespace rqf
