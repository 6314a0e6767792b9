#include "common/learning/basis.h"

#include <cmath>
#include <cstdlib>

#include <spdlog/spdlog.h>

namespace rqf {
namespace {

// Appends every exponent vector with entries >= 0 and total <= budget for dims [dim, d), in
// lexicographic order with the first dimension slowest.
void EnumerateExponents(int dim, int budget, std::vector<int>& prefix, std::vector<std::vector<int>>& out) {
  const int d = static_cast<int>(prefix.size());
  if (dim == d) {
    out.push_back(prefix);
    return;
  }
  for (int k = 0; k <= budget; ++k) {
    prefix[dim] = k;
    EnumerateExponents(dim + 1, budget - k, prefix, out);
  }
  prefix[dim] = 0;
}

}  // namespace

const char* BasisFamilyName(BasisFamily family) {
  switch (family) {
    case BasisFamily::kPolynomial:
      return "polynomial";
    case BasisFamily::kLegendre:
      return "legendre";
    case BasisFamily::kFourier:
      return "fourier";
  }
  return "unknown";
}

std::string BasisSpec::Validate() const {
  if (order < 0) return "basis.order must be >= 0, got " + std::to_string(order);
  if (action_dim < 1) return "basis.action_dim must be >= 1, got " + std::to_string(action_dim);
  if (order > 16 || action_dim > 16) return "basis.order and basis.action_dim must be <= 16";
  return "";
}

int BasisSize(int order, int action_dim) {
  // C(o + d, d) computed incrementally; exact for the small sizes a basis can have.
  long long result = 1;
  for (int i = 1; i <= action_dim; ++i) result = result * (order + i) / i;
  return static_cast<int>(result);
}

template <typename Scalar>
Basis<Scalar>::Basis(const BasisSpec& spec) : spec_(spec) {
  if (const std::string error = spec.Validate(); !error.empty()) {
    spdlog::critical("invalid BasisSpec: {}", error);
    std::abort();
  }
  std::vector<int> prefix(spec.action_dim, 0);
  EnumerateExponents(0, spec.order, prefix, exponents_);
  term_scale_ = Vector<Scalar>::Ones(size());
  if (spec.scale_by_inverse_norm) {
    for (int t = 0; t < size(); ++t) {
      int norm2 = 0;
      for (int k : exponents_[t]) norm2 += k * k;
      if (norm2 > 0) term_scale_[t] = Scalar(1) / Scalar(norm2);
    }
  }
}

template <typename Scalar>
void Basis<Scalar>::Evaluate(const MatrixRef<Scalar>& actions, Matrix<Scalar>* phi) const {
  const int d = spec_.action_dim;
  const int o = spec_.order;
  const Eigen::Index n = actions.cols();
  phi->resize(size(), n);

  if (spec_.family == BasisFamily::kFourier) {
    // phi_k = cos(pi * k . u), u = (a + 1) / 2.
    const Matrix<Scalar> u = (actions.array() + Scalar(1)) * Scalar(0.5);
    for (int t = 0; t < size(); ++t) {
      Eigen::Array<Scalar, 1, Eigen::Dynamic> arg = Eigen::Array<Scalar, 1, Eigen::Dynamic>::Zero(n);
      for (int j = 0; j < d; ++j) {
        if (exponents_[t][j] != 0) arg += Scalar(exponents_[t][j]) * u.row(j).array();
      }
      phi->row(t) = (Scalar(M_PI) * arg).cos().matrix() * term_scale_[t];
    }
    return;
  }

  // Univariate values per dimension: univariate[j] is ((o + 1) x n), row p = f_p(a_j).
  std::vector<Eigen::Array<Scalar, Eigen::Dynamic, Eigen::Dynamic>> univariate(d);
  for (int j = 0; j < d; ++j) {
    auto& u = univariate[j];
    u.resize(o + 1, n);
    const auto x = actions.row(j).array();
    u.row(0).setOnes();
    if (o >= 1) u.row(1) = x;
    for (int p = 1; p < o; ++p) {
      if (spec_.family == BasisFamily::kPolynomial) {
        u.row(p + 1) = u.row(p) * x;
      } else {  // Legendre: (p + 1) P_{p+1} = (2p + 1) x P_p - p P_{p-1}
        u.row(p + 1) = (Scalar(2 * p + 1) * x * u.row(p) - Scalar(p) * u.row(p - 1)) / Scalar(p + 1);
      }
    }
  }
  for (int t = 0; t < size(); ++t) {
    Eigen::Array<Scalar, 1, Eigen::Dynamic> term = univariate[0].row(exponents_[t][0]);
    for (int j = 1; j < d; ++j) {
      if (exponents_[t][j] != 0) term *= univariate[j].row(exponents_[t][j]);
    }
    phi->row(t) = term.matrix() * term_scale_[t];
  }
}

template <typename Scalar>
Matrix<Scalar> Basis<Scalar>::Evaluate(const MatrixRef<Scalar>& actions) const {
  Matrix<Scalar> phi;
  Evaluate(actions, &phi);
  return phi;
}

template class Basis<float>;
template class Basis<double>;

}  // namespace rqf
