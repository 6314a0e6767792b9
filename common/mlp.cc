#include "common/mlp.h"

#include <cmath>
#include <cstdlib>

#include <spdlog/spdlog.h>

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

template <typename Scalar>
void Mlp<Scalar>::Forward(const MatrixRef<Scalar>& input, MlpWorkspace<Scalar>* ws) const {
  const int layers = spec_.num_layers();
  const Eigen::Index batch = input.cols();
  ws->activations.resize(layers);
  for (int l = 0; l < layers; ++l) {
    Matrix<Scalar>& out = ws->activations[l];
    out.resize(spec_.layer_output(l), batch);
    if (l == 0) {
      out.noalias() = weight(0) * input;
    } else {
      out.noalias() = weight(l) * ws->activations[l - 1];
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

template <typename Scalar>
void Mlp<Scalar>::Backward(const MatrixRef<Scalar>& input, const MatrixRef<Scalar>& d_output,
                           MlpWorkspace<Scalar>* ws, Vector<Scalar>* gradient) const {
  const int layers = spec_.num_layers();
  gradient->resize(parameters_.size());
  Matrix<Scalar>& delta = ws->delta;
  Matrix<Scalar>& delta_next = ws->delta_next;
  delta = d_output;  // output layer is linear: dL/dz_{L-1} = dL/dy
  for (int l = layers - 1; l >= 0; --l) {
    Map grad_w(gradient->data() + weight_offset(l), spec_.layer_output(l), spec_.layer_input(l));
    Eigen::Map<Vector<Scalar>> grad_b(gradient->data() + bias_offset(l), spec_.layer_output(l));
    if (l == 0) {
      grad_w.noalias() = delta * input.transpose();
    } else {
      grad_w.noalias() = delta * ws->activations[l - 1].transpose();
    }
    grad_b.noalias() = delta.rowwise().sum();
    if (l == 0) break;  // no gradient w.r.t. the input is needed
    delta_next.resize(spec_.layer_input(l), delta.cols());
    delta_next.noalias() = weight(l).transpose() * delta;
    const auto a = ws->activations[l - 1].array();  // the activation that fed layer l
    if (spec_.activation == Activation::kTanh) {
      delta_next.array() *= (Scalar(1) - a.square());
    } else {
      delta_next.array() *= (a > Scalar(0)).template cast<Scalar>();
    }
    delta.swap(delta_next);
  }
}

template class Mlp<float>;
template class Mlp<double>;

}  // namespace rqf
