// QFunctional: one agent's action-value function in the Q-functionals form.
//
// A coefficient network maps an observation to the K coefficients of a basis over actions,
// Q(s, a) = c(s) . phi(a), so that the values of many actions in one state cost one small matrix
// product instead of one network pass each.
#pragma once

#include "common/learning/basis.h"
#include "common/eigen_types.h"
#include "common/learning/mlp.h"

namespace rqf {

struct QFunctionalSpec {
  int observation_dim = 42;                      // the Ant 4x2 per-agent observation
  std::vector<int> hidden_sizes{256, 256, 256};  // the paper's
  Activation activation = Activation::kTanh;
  BasisSpec basis;                               // polynomial, order 2, 2-d actions: K = 6

  MlpSpec network_spec() const {
    return MlpSpec{observation_dim, hidden_sizes, BasisSize(basis.order, basis.action_dim), activation};
  }
  std::string Validate() const;
};

template <typename Scalar>
class QFunctional {
 public:
  explicit QFunctional(const QFunctionalSpec& spec);

  const QFunctionalSpec& spec() const { return spec_; }
  const Basis<Scalar>& basis() const { return basis_; }
  Mlp<Scalar>& network() { return network_; }
  const Mlp<Scalar>& network() const { return network_; }
  int num_coefficients() const { return basis_.size(); }

  // observations: (obs_dim x B). After the call ws->output() holds the coefficients (K x B).
  void Coefficients(const MatrixRef<Scalar>& observations, MlpWorkspace<Scalar>* ws) const;

  // Q of B (state, action) pairs. observations: (obs_dim x B); actions: (action_dim x B).
  // Writes q (B) and leaves phi(actions) (K x B) in *phi for the backward pass.
  void Values(const MatrixRef<Scalar>& observations, const MatrixRef<Scalar>& actions, MlpWorkspace<Scalar>* ws,
              Matrix<Scalar>* phi, Vector<Scalar>* q) const;

  // Q of B states x M candidate actions: coefficients (K x B), candidates_phi = phi(candidates) (K x M).
  // Writes q: (M x B), column b holds the M values of state b.
  static void CandidateValues(const MatrixRef<Scalar>& coefficients, const MatrixRef<Scalar>& candidates_phi,
                              Matrix<Scalar>* q);

 private:
  QFunctionalSpec spec_;
  Basis<Scalar> basis_;
  Mlp<Scalar> network_;
};

extern template class QFunctional<float>;
extern template class QFunctional<double>;

}  // namespace rqf
