#include "common/learning/adam.h"

#include <cmath>

#include <gtest/gtest.h>

namespace rqf {
namespace {

TEST(AdamTest, StepsMatchTheBiasCorrectedFormula) {
  AdamOptions options;
  options.learning_rate = 0.01;
  Adam<double> adam(/*num_parameters=*/2, options);
  Vector<double> params(2);
  params << 1.0, -2.0;
  double m[2] = {0, 0}, v[2] = {0, 0}, p[2] = {1.0, -2.0};
  for (int t = 1; t <= 3; ++t) {
    Vector<double> grad(2);
    grad << 0.5 * t, -1.5 + t;
    adam.Step(grad, &params);
    for (int i = 0; i < 2; ++i) {
      m[i] = 0.9 * m[i] + 0.1 * grad[i];
      v[i] = 0.999 * v[i] + 0.001 * grad[i] * grad[i];
      const double m_hat = m[i] / (1 - std::pow(0.9, t));
      const double v_hat = v[i] / (1 - std::pow(0.999, t));
      p[i] -= 0.01 * m_hat / (std::sqrt(v_hat) + 1e-8);
      EXPECT_NEAR(params[i], p[i], 1e-12) << "step " << t << " parameter " << i;
    }
  }
  EXPECT_EQ(adam.step(), 3);
}

TEST(AdamTest, FirstStepMovesEachParameterByTheLearningRate) {
  Adam<float> adam(3, AdamOptions{});
  Vector<float> params = Vector<float>::Zero(3);
  Vector<float> grad(3);
  grad << 10.0f, -0.001f, 3.0f;
  adam.Step(grad, &params);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::abs(params[i]), 1e-4f, 1e-6f);
}

}  // namespace
}  // namespace rqf
