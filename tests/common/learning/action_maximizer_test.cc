#include "common/learning/action_maximizer.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace rqf {
namespace {

const BasisSpec kQuadratic{BasisFamily::kPolynomial, /*order=*/2, /*action_dim=*/2};

// Q(a) = c . [1, a2, a2^2, a1, a1 a2, a1^2].
double Quadratic(const Vector<double>& c, double a1, double a2) {
  return c[0] + c[1] * a2 + c[2] * a2 * a2 + c[3] * a1 + c[4] * a1 * a2 + c[5] * a1 * a1;
}

// The best value on a (n x n) grid over [-1, 1]^2, which includes the corners and edges.
double GridMaximum(const Vector<double>& c, int n) {
  double best = -1e300;
  for (int i = 0; i < n; ++i) {
    const double a1 = -1.0 + 2.0 * i / (n - 1);
    for (int k = 0; k < n; ++k) best = std::max(best, Quadratic(c, a1, -1.0 + 2.0 * k / (n - 1)));
  }
  return best;
}

TEST(ActionMaximizerTest, ExactQuadraticAgreesWithADenseGridSearch) {
  Basis<double> basis(kQuadratic);
  ActionMaximizer<double> exact(basis, {MaximizerMethod::kExactQuadratic});
  Rng rng(11);
  const int states = 24;
  Matrix<double> coefficients(6, states);
  for (Eigen::Index i = 0; i < coefficients.size(); ++i) coefficients.data()[i] = rng.Normal();
  // Also a concave bowl with its peak inside the box, and a saddle.
  coefficients.col(0) << 0.3, 0.2, -1.0, -0.4, 0.1, -2.0;
  coefficients.col(1) << 0.0, 0.0, 1.0, 0.0, 0.0, -1.0;
  Vector<double> values;
  Matrix<double> actions;
  exact.Maximize(coefficients, rng, &values, &actions);
  for (int s = 0; s < states; ++s) {
    const Vector<double> c = coefficients.col(s);
    const double grid = GridMaximum(c, 1001);
    EXPECT_GE(values[s], grid - 1e-9) << "state " << s;
    EXPECT_NEAR(values[s], grid, 1e-3) << "state " << s;
    EXPECT_NEAR(Quadratic(c, actions(0, s), actions(1, s)), values[s], 1e-9) << "the action attains the value";
    EXPECT_LE(actions.col(s).cwiseAbs().maxCoeff(), 1.0 + 1e-12);
  }
}

TEST(ActionMaximizerTest, ExactQuadraticFindsAnInteriorPeak) {
  Basis<double> basis(kQuadratic);
  ActionMaximizer<double> exact(basis, {MaximizerMethod::kExactQuadratic});
  // Q = -(a1 - 0.3)^2 - (a2 + 0.6)^2 = -a1^2 + 0.6 a1 - a2^2 - 1.2 a2 - 0.45
  Matrix<double> c(6, 1);
  c << -0.45, -1.2, -1.0, 0.6, 0.0, -1.0;
  Vector<double> values;
  Matrix<double> actions;
  Rng rng(0);
  exact.Maximize(c, rng, &values, &actions);
  EXPECT_NEAR(actions(0, 0), 0.3, 1e-12);
  EXPECT_NEAR(actions(1, 0), -0.6, 1e-12);
  EXPECT_NEAR(values[0], 0.0, 1e-12);
}

// With M uniform samples on [-1,1]^2, the chance that none lies within r of the maximiser (even in a
// corner, where only a quarter disc of area pi r^2 / 4 is inside the box) is (1 - pi r^2 / 16)^M.
// For M = 1000 and r = 0.265 that is below 1e-6, so the random search's shortfall is below L * r, L
// the largest gradient norm of Q over the box, except with probability 1e-6 per state.
TEST(ActionMaximizerTest, RandomSearchIsWithinItsExpectedTolerance) {
  Basis<double> basis(kQuadratic);
  ActionMaximizer<double> exact(basis, {MaximizerMethod::kExactQuadratic});
  ActionMaximizer<double> search(basis, {MaximizerMethod::kRandomSearch, /*num_samples=*/1000});
  Rng rng(5);
  const int states = 300;
  Matrix<double> coefficients(6, states);
  for (Eigen::Index i = 0; i < coefficients.size(); ++i) coefficients.data()[i] = rng.Normal();
  Vector<double> best, found;
  Matrix<double> found_actions;
  exact.Maximize(coefficients, rng, &best, nullptr);
  search.Maximize(coefficients, rng, &found, &found_actions);
  const double r = 0.265;
  // E[distance to the nearest sample] <= integral of exp(-M pi r^2 / 16) dr = sqrt(pi / (M pi / 16)) / 2.
  const double expected_distance = 0.5 * std::sqrt(16.0 / 1000.0);
  double mean_gap = 0.0, mean_bound = 0.0;
  for (int s = 0; s < states; ++s) {
    const Vector<double> c = coefficients.col(s);
    // grad = (c3 + c4 a2 + 2 c5 a1, c1 + 2 c2 a2 + c4 a1); its norm is largest at a corner.
    double lipschitz = 0.0;
    for (double a1 : {-1.0, 1.0}) {
      for (double a2 : {-1.0, 1.0}) {
        lipschitz = std::max(lipschitz, std::hypot(c[3] + c[4] * a2 + 2 * c[5] * a1, c[1] + 2 * c[2] * a2 + c[4] * a1));
      }
    }
    EXPECT_LE(found[s], best[s] + 1e-9) << "random search cannot beat the exact maximum";
    EXPECT_LE(best[s] - found[s], lipschitz * r) << "state " << s;
    EXPECT_NEAR(Quadratic(c, found_actions(0, s), found_actions(1, s)), found[s], 1e-9);
    mean_gap += (best[s] - found[s]) / states;
    mean_bound += lipschitz * expected_distance / states;
  }
  // On average the shortfall stays below L times the expected distance to the nearest candidate.
  EXPECT_LT(mean_gap, mean_bound);
}

TEST(ActionMaximizerTest, RandomSearchDrawsItsCandidatesFromTheRng) {
  Basis<float> basis(kQuadratic);
  ActionMaximizer<float> search(basis, {MaximizerMethod::kRandomSearch, 50});
  Rng a(9), b(9);
  Matrix<float> ca = search.SampleCandidates(a), cb = search.SampleCandidates(b);
  EXPECT_EQ(ca, cb);
  EXPECT_EQ(ca.rows(), 2);
  EXPECT_EQ(ca.cols(), 50);
  EXPECT_LE(ca.cwiseAbs().maxCoeff(), 1.0f);
}

TEST(ActionMaximizerTest, TopMeanIsTheMeanOfTheBestSampledValuesByHand) {
  Basis<double> basis(kQuadratic);
  ActionMaximizer<double> search(basis, {MaximizerMethod::kRandomSearch, 100});
  Matrix<double> coefficients(6, 3);
  Rng fill(4);
  for (Eigen::Index i = 0; i < coefficients.size(); ++i) coefficients.data()[i] = fill.Uniform(-1, 1);
  Rng rng(12), replay(12);
  Vector<double> top_mean, best;
  Matrix<double> best_action;
  search.TopMean(coefficients, /*top_count=*/7, rng, &top_mean, &best_action);
  // The same candidates, valued and sorted by hand.
  const Matrix<double> candidates = search.SampleCandidates(replay);
  for (int b = 0; b < 3; ++b) {
    std::vector<std::pair<double, int>> values;
    for (int m = 0; m < 100; ++m) {
      values.push_back({Quadratic(coefficients.col(b), candidates(0, m), candidates(1, m)), m});
    }
    std::sort(values.rbegin(), values.rend());
    double sum = 0;
    for (int k = 0; k < 7; ++k) sum += values[k].first;
    EXPECT_NEAR(top_mean[b], sum / 7, 1e-12) << "state " << b;
    EXPECT_EQ(best_action.col(b), candidates.col(values[0].second)) << "state " << b;
  }
  // top_count = 1 is the random search's maximum, from the same draw.
  Rng again(12);
  Vector<double> top_one;
  search.TopMean(coefficients, 1, again, &top_one, nullptr);
  Rng max_rng(12);
  search.Maximize(coefficients, max_rng, &best, nullptr);
  EXPECT_EQ(top_one, best);
}

TEST(ActionMaximizerTest, ExactMethodRejectsOtherBases) {
  MaximizerSpec spec{MaximizerMethod::kExactQuadratic};
  EXPECT_NE(spec.Validate({BasisFamily::kLegendre, 2, 2}).find("exact_quadratic"), std::string::npos);
  EXPECT_NE(spec.Validate({BasisFamily::kPolynomial, 3, 2}).find("order 3"), std::string::npos);
  EXPECT_EQ(spec.Validate(kQuadratic), "");
}

TEST(ActionMaximizerTest, ExactQuadraticWorksInThreeDimensions) {
  Basis<double> basis({BasisFamily::kPolynomial, 2, 3});
  ActionMaximizer<double> exact(basis, {MaximizerMethod::kExactQuadratic});
  ActionMaximizer<double> search(basis, {MaximizerMethod::kRandomSearch, 200000});
  Rng rng(2);
  Matrix<double> coefficients(basis.size(), 8);
  for (Eigen::Index i = 0; i < coefficients.size(); ++i) coefficients.data()[i] = rng.Normal();
  Vector<double> best, found;
  exact.Maximize(coefficients, rng, &best, nullptr);
  search.Maximize(coefficients, rng, &found, nullptr);
  for (int s = 0; s < 8; ++s) {
    EXPECT_GE(best[s], found[s] - 1e-9);
    EXPECT_NEAR(best[s], found[s], 0.05);
  }
}

}  // namespace
}  // namespace rqf
