// ActionMaximizer: max_a Q(s, a) over the action box [-1, 1]^d for a batch of states, given their
// basis coefficients. Used for acting greedily and for the TD target max_a' Q_target(s', a').
//
// kRandomSearch (the original Q-functionals code, and the default): M actions drawn uniformly from the
//   box — ONE candidate set per call, shared by every state of the batch, so that the values are a
//   single (M x K) x (K x B) product — and the best of them is taken. No refinement. Its value is a
//   lower bound of the true maximum.
// kExactQuadratic (polynomial basis of order 2 only): the exact maximum. A quadratic's maximum over a
//   box lies at a critical point of its restriction to the relative interior of some face of the box,
//   so every one of the 3^d faces (each dimension free, at -1 or at +1) is tried: the free dimensions
//   solve H_ff a_f = -(g_f + H_fx a_x), and the solution counts if it lies inside the box. Faces whose
//   reduced Hessian is singular are skipped: their maximum is attained on their boundary, a smaller face.
#pragma once

#include <string>

#include "common/learning/basis.h"
#include "common/eigen_types.h"
#include "common/rng.h"

namespace rqf {

enum class MaximizerMethod { kRandomSearch, kExactQuadratic };

const char* MaximizerMethodName(MaximizerMethod method);

struct MaximizerSpec {
  MaximizerMethod method = MaximizerMethod::kRandomSearch;
  int num_samples = 1000;  // M, for kRandomSearch

  // Empty if this method can maximise over `basis`, else a message naming the field.
  std::string Validate(const BasisSpec& basis) const;
};

template <typename Scalar>
class ActionMaximizer {
 public:
  // REQUIRES: spec.Validate(basis.spec()) is empty (dies otherwise). Keeps a reference to `basis`.
  ActionMaximizer(const Basis<Scalar>& basis, const MaximizerSpec& spec);

  const MaximizerSpec& spec() const { return spec_; }

  // coefficients: (K x B). Writes the maximum value of each state into best_values (B) and, when
  // best_actions is not null, the maximising action into it (action_dim x B). Random search draws its
  // candidates from `rng`; the exact method does not touch it.
  void Maximize(const MatrixRef<Scalar>& coefficients, Rng& rng, Vector<Scalar>* best_values,
                Matrix<Scalar>* best_actions) const;

  // Random search only: the mean of the `top_count` largest of the M sampled values of each state
  // (the Q-functionals code's TD3-style "quantile" bootstrap; top_count = 1 is Maximize's value), written
  // into mean_values (B), and the best sampled action into best_actions (action_dim x B) when not null.
  // The candidates are drawn from `rng` exactly as Maximize draws them. REQUIRES: 1 <= top_count <= M.
  void TopMean(const MatrixRef<Scalar>& coefficients, int top_count, Rng& rng, Vector<Scalar>* mean_values,
               Matrix<Scalar>* best_actions) const;

  // Draws M candidate actions uniformly from [-1, 1]^d: (action_dim x M).
  Matrix<Scalar> SampleCandidates(Rng& rng) const;

 private:
  void MaximizeByRandomSearch(const MatrixRef<Scalar>& coefficients, Rng& rng, Vector<Scalar>* best_values,
                              Matrix<Scalar>* best_actions) const;
  void MaximizeExactly(const MatrixRef<Scalar>& coefficients, Vector<Scalar>* best_values,
                       Matrix<Scalar>* best_actions) const;

  const Basis<Scalar>& basis_;
  MaximizerSpec spec_;
};

extern template class ActionMaximizer<float>;
extern template class ActionMaximizer<double>;

}  // namespace rqf
