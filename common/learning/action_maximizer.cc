#include "common/learning/action_maximizer.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include <Eigen/LU>
#include <spdlog/spdlog.h>

namespace rqf {

const char* MaximizerMethodName(MaximizerMethod method) {
  switch (method) {
    case MaximizerMethod::kRandomSearch:
      return "random_search";
    case MaximizerMethod::kExactQuadratic:
      return "exact_quadratic";
  }
  return "unknown";
}

std::string MaximizerSpec::Validate(const BasisSpec& basis) const {
  if (method == MaximizerMethod::kRandomSearch && num_samples < 1) {
    return "maximizer.num_samples must be >= 1, got " + std::to_string(num_samples);
  }
  if (method == MaximizerMethod::kExactQuadratic) {
    if (basis.family != BasisFamily::kPolynomial || basis.order != 2) {
      return std::string("maximizer.method exact_quadratic needs a polynomial basis of order 2, got ") +
             BasisFamilyName(basis.family) + " of order " + std::to_string(basis.order);
    }
    if (basis.action_dim > 8) return "maximizer.method exact_quadratic supports action_dim <= 8";
  }
  return "";
}

template <typename Scalar>
ActionMaximizer<Scalar>::ActionMaximizer(const Basis<Scalar>& basis, const MaximizerSpec& spec)
    : basis_(basis), spec_(spec) {
  if (const std::string error = spec.Validate(basis.spec()); !error.empty()) {
    spdlog::critical("invalid MaximizerSpec: {}", error);
    std::abort();
  }
}

template <typename Scalar>
Matrix<Scalar> ActionMaximizer<Scalar>::SampleCandidates(Rng& rng) const {
  Matrix<Scalar> candidates(basis_.action_dim(), spec_.num_samples);
  for (Eigen::Index i = 0; i < candidates.size(); ++i) {
    candidates.data()[i] = Scalar(2.0 * rng.Uniform() - 1.0);
  }
  return candidates;
}

template <typename Scalar>
void ActionMaximizer<Scalar>::Maximize(const MatrixRef<Scalar>& coefficients, Rng& rng, Vector<Scalar>* best_values,
                                       Matrix<Scalar>* best_actions) const {
  if (spec_.method == MaximizerMethod::kRandomSearch) {
    MaximizeByRandomSearch(coefficients, rng, best_values, best_actions);
  } else {
    MaximizeExactly(coefficients, best_values, best_actions);
  }
}

template <typename Scalar>
void ActionMaximizer<Scalar>::MaximizeByRandomSearch(const MatrixRef<Scalar>& coefficients, Rng& rng,
                                                     Vector<Scalar>* best_values,
                                                     Matrix<Scalar>* best_actions) const {
  const Matrix<Scalar> candidates = SampleCandidates(rng);        // (d x M)
  const Matrix<Scalar> phi_t = basis_.Evaluate(candidates).transpose();  // (M x K)
  const Eigen::Index batch = coefficients.cols();
  best_values->resize(batch);
  if (best_actions) best_actions->resize(basis_.action_dim(), batch);
  // Blocks of states keep the (M x block) value matrix small: in cache, and below the size at which
  // malloc maps fresh pages for every call.
  constexpr Eigen::Index kBlock = 16;
  Matrix<Scalar> values;
  for (Eigen::Index begin = 0; begin < batch; begin += kBlock) {
    const Eigen::Index n = std::min(kBlock, batch - begin);
    values.resize(phi_t.rows(), n);
    values.noalias() = phi_t * coefficients.middleCols(begin, n);
    if (best_actions) {
      for (Eigen::Index b = 0; b < n; ++b) {
        Eigen::Index best;
        (*best_values)[begin + b] = values.col(b).maxCoeff(&best);
        best_actions->col(begin + b) = candidates.col(best);
      }
    } else {
      // Without the index Eigen vectorises the reduction.
      best_values->segment(begin, n) = values.colwise().maxCoeff().transpose();
    }
  }
}

template <typename Scalar>
void ActionMaximizer<Scalar>::TopMean(const MatrixRef<Scalar>& coefficients, int top_count, Rng& rng,
                                      Vector<Scalar>* mean_values, Matrix<Scalar>* best_actions) const {
  if (spec_.method != MaximizerMethod::kRandomSearch || top_count < 1 || top_count > spec_.num_samples) {
    spdlog::critical("ActionMaximizer::TopMean: the mean of the top {} of {} samples ({})", top_count,
                     spec_.num_samples, MaximizerMethodName(spec_.method));
    std::abort();
  }
  const Matrix<Scalar> candidates = SampleCandidates(rng);               // (d x M)
  const Matrix<Scalar> phi_t = basis_.Evaluate(candidates).transpose();  // (M x K)
  const Eigen::Index batch = coefficients.cols();
  mean_values->resize(batch);
  if (best_actions) best_actions->resize(basis_.action_dim(), batch);
  Matrix<Scalar> values;             // (M x 1): one state's values at a time
  std::vector<Eigen::Index> order;  // candidate indices, the top_count best first after partial sorting
  order.resize(phi_t.rows());
  for (Eigen::Index b = 0; b < batch; ++b) {
    values.noalias() = phi_t * coefficients.col(b);
    for (Eigen::Index i = 0; i < Eigen::Index(order.size()); ++i) order[i] = i;
    // Ties are broken by index, so the result does not depend on the sort's internals.
    std::partial_sort(order.begin(), order.begin() + top_count, order.end(), [&](Eigen::Index x, Eigen::Index y) {
      return values(x, 0) > values(y, 0) || (values(x, 0) == values(y, 0) && x < y);
    });
    double sum = 0.0;  // in the order of rank, so deterministic
    for (int k = 0; k < top_count; ++k) sum += double(values(order[k], 0));
    (*mean_values)[b] = Scalar(sum / top_count);
    if (best_actions) best_actions->col(b) = candidates.col(order[0]);
  }
}

template <typename Scalar>
void ActionMaximizer<Scalar>::MaximizeExactly(const MatrixRef<Scalar>& coefficients, Vector<Scalar>* best_values,
                                              Matrix<Scalar>* best_actions) const {
  const int d = basis_.action_dim();
  const auto& exponents = basis_.exponents();
  const auto& scale = basis_.term_scale();
  const Eigen::Index batch = coefficients.cols();
  best_values->resize(batch);
  if (best_actions) best_actions->resize(d, batch);

  int num_faces = 1;
  for (int j = 0; j < d; ++j) num_faces *= 3;

  // Work in double whatever Scalar is: the face systems are tiny and conditioning matters. Fixed
  // maximum sizes keep them off the heap.
  using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 8, 8>;
  using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1>;
  SmallMatrix hessian(d, d);
  SmallVector gradient(d), a(d), best_a(d);
  std::vector<int> free_dims;
  free_dims.reserve(d);
  for (Eigen::Index b = 0; b < batch; ++b) {
    // Q(a) = q0 + g.a + a^T H a / 2 from the order-2 terms.
    double q0 = 0.0;
    gradient.setZero();
    hessian.setZero();
    for (size_t t = 0; t < exponents.size(); ++t) {
      const double c = double(coefficients(t, b)) * double(scale[t]);
      int first = -1, second = -1, total = 0;
      for (int j = 0; j < d; ++j) {
        total += exponents[t][j];
        for (int r = 0; r < exponents[t][j]; ++r) (first < 0 ? first : second) = j;
      }
      if (total == 0) {
        q0 += c;
      } else if (total == 1) {
        gradient[first] += c;
      } else if (first == second) {
        hessian(first, first) += 2.0 * c;
      } else {
        hessian(first, second) += c;
        hessian(second, first) += c;
      }
    }
    auto value_at = [&](const SmallVector& x) { return q0 + gradient.dot(x) + 0.5 * x.dot(hessian * x); };

    double best = -std::numeric_limits<double>::infinity();
    for (int face = 0; face < num_faces; ++face) {
      // Digit j of `face` in base 3: 0 = free, 1 = at -1, 2 = at +1.
      free_dims.clear();
      int code = face;
      for (int j = 0; j < d; ++j, code /= 3) {
        const int digit = code % 3;
        if (digit == 0) {
          free_dims.push_back(j);
          a[j] = 0.0;
        } else {
          a[j] = digit == 1 ? -1.0 : 1.0;
        }
      }
      if (!free_dims.empty()) {
        const int f = static_cast<int>(free_dims.size());
        SmallMatrix h_ff(f, f);
        SmallVector rhs(f);
        for (int r = 0; r < f; ++r) {
          rhs[r] = -gradient[free_dims[r]];
          for (int j = 0; j < d; ++j) {
            if (a[j] != 0.0) rhs[r] -= hessian(free_dims[r], j) * a[j];  // fixed dims only (free ones are 0)
          }
          for (int s = 0; s < f; ++s) h_ff(r, s) = hessian(free_dims[r], free_dims[s]);
        }
        Eigen::FullPivLU<SmallMatrix> lu(h_ff);
        if (!lu.isInvertible()) continue;
        const SmallVector solution = lu.solve(rhs);
        bool inside = true;
        for (int r = 0; r < f; ++r) inside = inside && std::abs(solution[r]) <= 1.0;
        if (!inside) continue;
        for (int r = 0; r < f; ++r) a[free_dims[r]] = solution[r];
      }
      const double value = value_at(a);
      if (value > best) {
        best = value;
        best_a = a;
      }
    }
    (*best_values)[b] = Scalar(best);
    if (best_actions) best_actions->col(b) = best_a.cast<Scalar>();
  }
}

template class ActionMaximizer<float>;
template class ActionMaximizer<double>;

}  // namespace rqf
