#include "common/learning/adam.h"

#include <cmath>

namespace rqf {

template <typename Scalar>
Adam<Scalar>::Adam(int64_t num_parameters, const AdamOptions& options)
    : options_(options), m_(Vector<Scalar>::Zero(num_parameters)), v_(Vector<Scalar>::Zero(num_parameters)) {}

template <typename Scalar>
void Adam<Scalar>::Step(const Vector<Scalar>& gradient, Vector<Scalar>* parameters) {
  ++step_;
  const Scalar b1 = Scalar(options_.beta1);
  const Scalar b2 = Scalar(options_.beta2);
  const double correction1 = 1.0 - std::pow(options_.beta1, double(step_));
  const double correction2 = 1.0 - std::pow(options_.beta2, double(step_));
  // PyTorch's arrangement: p -= (lr / c1) * m / (sqrt(v) / sqrt(c2) + eps).
  const Scalar step_size = Scalar(options_.learning_rate / correction1);
  const Scalar inv_sqrt_c2 = Scalar(1.0 / std::sqrt(correction2));
  const Scalar eps = Scalar(options_.epsilon);
  m_.array() = b1 * m_.array() + (Scalar(1) - b1) * gradient.array();
  v_.array() = b2 * v_.array() + (Scalar(1) - b2) * gradient.array().square();
  parameters->array() -= step_size * m_.array() / (v_.array().sqrt() * inv_sqrt_c2 + eps);
}

template class Adam<float>;
template class Adam<double>;

}  // namespace rqf
