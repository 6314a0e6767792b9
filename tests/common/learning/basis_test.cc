#include "common/learning/basis.h"

#include <cmath>

#include <gtest/gtest.h>

namespace rqf {
namespace {

TEST(BasisTest, SizeIsOPlusDChooseD) {
  EXPECT_EQ(BasisSize(/*order=*/2, /*action_dim=*/2), 6);
  EXPECT_EQ(BasisSize(/*order=*/3, /*action_dim=*/2), 10);
  EXPECT_EQ(BasisSize(/*order=*/2, /*action_dim=*/3), 10);
  EXPECT_EQ(BasisSize(/*order=*/4, /*action_dim=*/3), 35);
  EXPECT_EQ(BasisSize(/*order=*/0, /*action_dim=*/5), 1);
  EXPECT_EQ(BasisSize(/*order=*/5, /*action_dim=*/1), 6);
  for (BasisFamily family : {BasisFamily::kPolynomial, BasisFamily::kLegendre, BasisFamily::kFourier}) {
    for (int o = 0; o <= 4; ++o) {
      for (int d = 1; d <= 4; ++d) {
        Basis<double> basis({family, o, d});
        EXPECT_EQ(basis.size(), BasisSize(o, d)) << BasisFamilyName(family) << " o=" << o << " d=" << d;
        Matrix<double> actions = Matrix<double>::Random(d, 7);
        EXPECT_EQ(basis.Evaluate(actions).rows(), BasisSize(o, d));
        EXPECT_EQ(basis.Evaluate(actions).cols(), 7);
      }
    }
  }
}

TEST(BasisTest, TermOrderHasTheFirstDimensionSlowest) {
  Basis<double> basis({BasisFamily::kPolynomial, /*order=*/2, /*action_dim=*/2});
  const std::vector<std::vector<int>> expected = {{0, 0}, {0, 1}, {0, 2}, {1, 0}, {1, 1}, {2, 0}};
  EXPECT_EQ(basis.exponents(), expected);
}

TEST(BasisTest, PolynomialOrderTwoMatchesThePaperTermsOnKnownPoints) {
  Basis<double> basis({BasisFamily::kPolynomial, 2, 2});
  Matrix<double> actions(2, 3);
  actions << 0.5, -1.0, 0.0,   // a1
      -0.25, 1.0, 0.0;         // a2
  const Matrix<double> phi = basis.Evaluate(actions);
  for (int i = 0; i < 3; ++i) {
    const double a1 = actions(0, i), a2 = actions(1, i);
    const double expected[6] = {1, a2, a2 * a2, a1, a1 * a2, a1 * a1};
    for (int t = 0; t < 6; ++t) EXPECT_DOUBLE_EQ(phi(t, i), expected[t]) << "term " << t << " point " << i;
  }
}

TEST(BasisTest, LegendreTermsAreProductsOfLegendrePolynomials) {
  Basis<double> basis({BasisFamily::kLegendre, /*order=*/3, /*action_dim=*/2});
  Matrix<double> actions(2, 1);
  actions << 0.3, -0.7;
  const Matrix<double> phi = basis.Evaluate(actions);
  auto p = [](int n, double x) {
    switch (n) {
      case 0: return 1.0;
      case 1: return x;
      case 2: return (3 * x * x - 1) / 2;
      default: return (5 * x * x * x - 3 * x) / 2;
    }
  };
  for (int t = 0; t < basis.size(); ++t) {
    const auto& k = basis.exponents()[t];
    EXPECT_NEAR(phi(t, 0), p(k[0], 0.3) * p(k[1], -0.7), 1e-12);
  }
}

TEST(BasisTest, FourierTermsAreCosinesOfTheNormalisedAction) {
  Basis<double> basis({BasisFamily::kFourier, /*order=*/2, /*action_dim=*/2});
  Matrix<double> actions(2, 1);
  actions << -1.0, 0.5;  // u = (0, 0.75)
  const Matrix<double> phi = basis.Evaluate(actions);
  for (int t = 0; t < basis.size(); ++t) {
    const auto& k = basis.exponents()[t];
    EXPECT_NEAR(phi(t, 0), std::cos(M_PI * (k[0] * 0.0 + k[1] * 0.75)), 1e-12);
  }
}

TEST(BasisTest, InverseNormScalingDividesEachTermByItsSquaredExponentNorm) {
  Basis<double> basis({BasisFamily::kPolynomial, 2, 2, /*scale_by_inverse_norm=*/true});
  Matrix<double> actions = Matrix<double>::Constant(2, 1, 1.0);  // every unscaled term is 1
  const Matrix<double> phi = basis.Evaluate(actions);
  const double expected[6] = {1, 1, 0.25, 1, 0.5, 0.25};
  for (int t = 0; t < 6; ++t) EXPECT_DOUBLE_EQ(phi(t, 0), expected[t]);
}

TEST(BasisTest, InvalidSpecNamesTheField) {
  EXPECT_NE(BasisSpec({BasisFamily::kPolynomial, -1, 2}).Validate().find("basis.order"), std::string::npos);
  EXPECT_NE(BasisSpec({BasisFamily::kPolynomial, 2, 0}).Validate().find("basis.action_dim"), std::string::npos);
  EXPECT_EQ(BasisSpec({BasisFamily::kPolynomial, 2, 2}).Validate(), "");
}

}  // namespace
}  // namespace rqf
