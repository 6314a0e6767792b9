// Summary statistics of an evaluation round: mean return with a 95% confidence interval from Student's
// t distribution (the paper reports "mean ± 95% CI" over few runs and many episodes; t is exact for a
// normal sample of any size and tends to the normal 1.96 as the round grows).
#pragma once

#include <vector>

namespace rqf {

// The two-sided 95% critical value t_{0.975, dof} of Student's t with `dof` >= 1 degrees of freedom,
// computed from the closed form of the t CDF for integer dof (no table), to about 1e-9.
double StudentT95(int dof);

struct ReturnSummary {
  int count = 0;
  double mean = 0;
  double stddev = 0;  // sample standard deviation (n - 1 in the denominator); 0 for one value
  double ci95 = 0;    // half-width: t_{0.975, n-1} * stddev / sqrt(n); NaN for fewer than 2 values
};

// REQUIRES: values not empty.
ReturnSummary SummarizeReturns(const std::vector<double>& values);

}  // namespace rqf
