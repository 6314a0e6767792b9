#include "learner/round_statistics.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace rqf {
namespace {

// P(|T| < t) for Student's t with integer dof (the classical finite series in theta = atan(t / sqrt(dof))).
double CentralProbability(double t, int dof) {
  const double theta = std::atan(t / std::sqrt(double(dof)));
  const double s = std::sin(theta);
  const double c = std::cos(theta);
  const double c2 = c * c;
  if (dof % 2 == 1) {
    // (2/pi) [theta + s (c + 2/3 c^3 + (2*4)/(3*5) c^5 + ... up to c^(dof-2))]
    double sum = 0;
    if (dof > 1) {
      double term = c;
      sum = term;
      for (int k = 3; k <= dof - 2; k += 2) {
        term *= c2 * double(k - 1) / double(k);
        sum += term;
      }
    }
    return 2.0 / std::numbers::pi * (theta + s * sum);
  }
  // s [1 + 1/2 c^2 + (1*3)/(2*4) c^4 + ... up to c^(dof-2)]
  double term = 1;
  double sum = 1;
  for (int k = 2; k <= dof - 2; k += 2) {
    term *= c2 * double(k - 1) / double(k);
    sum += term;
  }
  return s * sum;
}

}  // namespace

double StudentT95(int dof) {
  if (dof < 1) return std::numeric_limits<double>::quiet_NaN();
  // Beyond 10^4 dof t differs from the normal quantile by < 1e-4 (and the series would cost dof terms).
  if (dof > 10000) return 1.959963984540054;
  // Bisection on the monotone P(|T| < t) = 0.95; the critical value lies in (1.95, 12.71].
  double lo = 1.9, hi = 13.0;
  for (int i = 0; i < 100 && hi - lo > 1e-12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (CentralProbability(mid, dof) < 0.95 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

ReturnSummary SummarizeReturns(const std::vector<double>& values) {
  ReturnSummary summary;
  summary.count = static_cast<int>(values.size());
  if (values.empty()) return summary;
  double sum = 0;
  for (double v : values) sum += v;
  summary.mean = sum / summary.count;
  if (summary.count < 2) {
    summary.ci95 = std::numeric_limits<double>::quiet_NaN();
    return summary;
  }
  double squares = 0;
  for (double v : values) squares += (v - summary.mean) * (v - summary.mean);
  summary.stddev = std::sqrt(squares / (summary.count - 1));
  summary.ci95 = StudentT95(summary.count - 1) * summary.stddev / std::sqrt(double(summary.count));
  return summary;
}

}  // namespace rqf
