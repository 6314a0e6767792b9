// Basis functions over the action space of a Q-functional: Q(s, a) = c(s) . phi(a).
//
// A basis of order o over actions of dimension d has K = C(o + d, d) terms, one per exponent vector
// k = (k_1, ..., k_d) with k_j >= 0 and sum_j k_j <= o.
//
// Term order (the original Q-functionals code's): exponent vectors in lexicographic order with the
// FIRST action dimension varying SLOWEST. For d = 2, o = 2 the terms are
//   k = (0,0) (0,1) (0,2) (1,0) (1,1) (2,0)   i.e.   phi = [1, a2, a2^2, a1, a1 a2, a1^2].
//
// Families (a_j in [-1, 1]):
//   kPolynomial: phi_k(a) = prod_j a_j^k_j                       (the paper's, order 2)
//   kLegendre:   phi_k(a) = prod_j P_{k_j}(a_j), P the Legendre polynomials
//   kFourier:    phi_k(a) = cos(pi * k . u), u_j = (a_j + 1) / 2 in [0, 1]   (Konidaris' Fourier basis,
//                cosine terms only, so that K stays C(o + d, d))
// Optionally each term is scaled by 1 / ||k||^2 (k = 0 by 1), as in the original code; off by default
// because the paper does not mention it.
#pragma once

#include <string>
#include <vector>

#include "common/eigen_types.h"

namespace rqf {

enum class BasisFamily { kPolynomial, kLegendre, kFourier };

const char* BasisFamilyName(BasisFamily family);

struct BasisSpec {
  BasisFamily family = BasisFamily::kPolynomial;
  int order = 2;       // o >= 0
  int action_dim = 2;  // d >= 1
  bool scale_by_inverse_norm = false;

  // Empty if valid, else a message naming the bad field.
  std::string Validate() const;
};

// C(o + d, d): the number of basis terms.
int BasisSize(int order, int action_dim);

template <typename Scalar>
class Basis {
 public:
  // REQUIRES: spec.Validate() is empty (dies otherwise).
  explicit Basis(const BasisSpec& spec);

  const BasisSpec& spec() const { return spec_; }
  int size() const { return static_cast<int>(exponents_.size()); }
  int action_dim() const { return spec_.action_dim; }

  // The exponent vector of every term, in the documented order: size() vectors of action_dim ints.
  const std::vector<std::vector<int>>& exponents() const { return exponents_; }
  // Per-term scale (1 unless scale_by_inverse_norm): (size()).
  const Vector<Scalar>& term_scale() const { return term_scale_; }

  // actions: (action_dim x n), one action per column. Returns phi: (size() x n).
  void Evaluate(const MatrixRef<Scalar>& actions, Matrix<Scalar>* phi) const;
  Matrix<Scalar> Evaluate(const MatrixRef<Scalar>& actions) const;

 private:
  BasisSpec spec_;
  std::vector<std::vector<int>> exponents_;
  Vector<Scalar> term_scale_;
};

extern template class Basis<float>;
extern template class Basis<double>;

}  // namespace rqf
