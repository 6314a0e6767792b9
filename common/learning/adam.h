// Adam over one contiguous parameter buffer (Kingma & Ba; bias-corrected, PyTorch's defaults).
#pragma once

#include <cstdint>

#include "common/eigen_types.h"

namespace rqf {

struct AdamOptions {
  double learning_rate = 1e-4;  // the paper's
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
};

template <typename Scalar>
class Adam {
 public:
  Adam(int64_t num_parameters, const AdamOptions& options);

  // parameters -= lr * m_hat / (sqrt(v_hat) + eps), after folding `gradient` into the moments.
  // REQUIRES: parameters and gradient have num_parameters() entries.
  void Step(const Vector<Scalar>& gradient, Vector<Scalar>* parameters);

  int64_t num_parameters() const { return m_.size(); }
  int64_t step() const { return step_; }
  const AdamOptions& options() const { return options_; }

  // The optimiser state, for checkpoints: first and second moments and the step count.
  Vector<Scalar>& first_moment() { return m_; }
  Vector<Scalar>& second_moment() { return v_; }
  const Vector<Scalar>& first_moment() const { return m_; }
  const Vector<Scalar>& second_moment() const { return v_; }
  void set_step(int64_t step) { step_ = step; }

 private:
  AdamOptions options_;
  Vector<Scalar> m_;
  Vector<Scalar> v_;
  int64_t step_ = 0;
};

extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace rqf
