// The uniform-random policy's mean return: the baseline every learning curve starts from.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <random>
#include <vector>

#include "actor/ant_env.h"

namespace rqf {
namespace {

TEST(RandomPolicyReturnTest, TwoHundredEpisodesGiveAFiniteMeanWithATightConfidenceInterval) {
  constexpr int kEpisodes = 200;
  AntEnv env(AntModel::Load(), AntEnvConfig{.seed = 2024});
  std::mt19937_64 policy(2024);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::vector<double> returns;
  int flips = 0;
  double forward_sum = 0.0;
  int steps = 0;
  for (int episode = 0; episode < kEpisodes; ++episode) {
    env.Reset();
    double ret = 0.0;
    StepResult r;
    while (!r.done()) {
      JointAction a;
      for (auto& agent : a) {
        for (float& v : agent) v = uniform(policy);
      }
      r = env.Step(a);
      ret += r.reward.total;
      forward_sum += r.reward.forward;
      ++steps;
      ASSERT_FALSE(r.diverged);
    }
    flips += r.terminal ? 1 : 0;
    returns.push_back(ret);
  }
  double mean = 0.0;
  for (double g : returns) mean += g;
  mean /= kEpisodes;
  double var = 0.0;
  for (double g : returns) var += (g - mean) * (g - mean);
  var /= (kEpisodes - 1);
  const double half_width = 1.96 * std::sqrt(var / kEpisodes);
  spdlog::info(
      "uniform-random policy: mean return {:.3f} +- {:.3f} (95% CI, {} episodes), flips {}, "
      "mean forward velocity {:.4f} m/s",
      mean, half_width, kEpisodes, flips, forward_sum / steps);
  RecordProperty("mean_return", std::to_string(mean));
  RecordProperty("ci95_half_width", std::to_string(half_width));
  RecordProperty("flips", flips);

  ASSERT_TRUE(std::isfinite(mean));
  // Each step's reward is bounded by the control cost (8 x 0.5 x 1 = 4) below the stable bonus, plus the
  // torso's forward speed; a flip costs 100. So an episode without a flip cannot lose more than 4 per step.
  for (double g : returns) EXPECT_GT(g, -100.0 - 4.0 * 100 - 100.0);
  EXPECT_LT(half_width, 0.25 * std::abs(mean) + 5.0);
  // A random policy has no preferred direction: its mean forward speed is near zero.
  EXPECT_LT(std::abs(forward_sum / steps), 0.2);
}

}  // namespace
}  // namespace rqf
