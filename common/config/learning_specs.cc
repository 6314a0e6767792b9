#include "common/config/learning_specs.h"

namespace rqf {

QFunctionalSpec QFunctionalSpecFromConfig(const config::RunConfig& config, int observation_dim, int action_dim) {
  const config::NetworkConfig& network = config.network();
  QFunctionalSpec spec;
  spec.observation_dim = observation_dim;
  spec.hidden_sizes.assign(network.hidden_sizes().begin(), network.hidden_sizes().end());
  spec.activation = network.activation() == config::RELU ? Activation::kRelu : Activation::kTanh;
  switch (network.basis()) {
    case config::LEGENDRE:
      spec.basis.family = BasisFamily::kLegendre;
      break;
    case config::FOURIER:
      spec.basis.family = BasisFamily::kFourier;
      break;
    default:
      spec.basis.family = BasisFamily::kPolynomial;
      break;
  }
  spec.basis.order = network.basis_order();
  spec.basis.action_dim = action_dim;
  spec.basis.scale_by_inverse_norm = network.inverse_norm_scaling();
  return spec;
}

MaximizerSpec MaximizerSpecFromConfig(const config::RunConfig& config) {
  MaximizerSpec spec;
  if (config.action_maximizer().has_exact_quadratic()) {
    spec.method = MaximizerMethod::kExactQuadratic;
  } else {
    spec.method = MaximizerMethod::kRandomSearch;
    spec.num_samples = config.action_maximizer().random_search().num_samples();
  }
  return spec;
}

}  // namespace rqf
