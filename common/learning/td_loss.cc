#include "common/learning/td_loss.h"

namespace rqf {

const char* TdLossName(TdLoss loss) {
  switch (loss) {
    case TdLoss::kSquared:
      return "squared";
    case TdLoss::kHuber:
      return "huber";
  }
  return "unknown";
}

template <typename Scalar>
double TdLossAndGradient(const TdLossSpec& spec, const Vector<Scalar>& td, Vector<Scalar>* d_loss) {
  const Eigen::Index b = td.size();
  if (spec.kind == TdLoss::kSquared) {
    if (d_loss) *d_loss = (Scalar(2) / Scalar(b)) * td;
    return double(td.squaredNorm()) / double(b);
  }
  const Scalar delta = Scalar(spec.huber_delta);
  const auto abs_td = td.array().abs();
  const auto quadratic = Scalar(0.5) * td.array().square();
  const auto linear = delta * (abs_td - Scalar(0.5) * delta);
  const double sum = double((abs_td <= delta).select(quadratic, linear).sum());
  if (d_loss) *d_loss = (td.array().max(-delta).min(delta) / Scalar(b)).matrix();
  return sum / double(b);
}

template double TdLossAndGradient(const TdLossSpec&, const Vector<float>&, Vector<float>*);
template double TdLossAndGradient(const TdLossSpec&, const Vector<double>&, Vector<double>*);

}  // namespace rqf
