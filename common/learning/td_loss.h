// The loss of the TD errors e = y - Q of a batch, and its gradient with respect to each e.
//
//   kSquared (paper): L = mean_b e_b^2,                  dL/de_b = 2 e_b / B.
//   kHuber (smooth-L1 with threshold delta): L = mean_b h(e_b), h(e) = e^2 / 2 for |e| <= delta and
//     delta (|e| - delta / 2) beyond; dL/de_b = clamp(e_b, -delta, delta) / B. A single large TD error
//     pulls no harder than delta, however far the bootstrap target has run.
#pragma once

#include "common/eigen_types.h"

namespace rqf {

enum class TdLoss { kSquared, kHuber };

const char* TdLossName(TdLoss loss);

struct TdLossSpec {
  TdLoss kind = TdLoss::kSquared;
  double huber_delta = 1.0;  // kHuber only; > 0
};

// Returns L of the B errors `td` and writes dL/de into *d_loss (B), when not null.
template <typename Scalar>
double TdLossAndGradient(const TdLossSpec& spec, const Vector<Scalar>& td, Vector<Scalar>* d_loss);

}  // namespace rqf
