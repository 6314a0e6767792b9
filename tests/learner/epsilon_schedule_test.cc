#include "learner/epsilon_schedule.h"

#include <gtest/gtest.h>

namespace rqf {
namespace {

TEST(EpsilonScheduleTest, DecaysLinearlyByGlobalEpisodeThenStaysAtTheEnd) {
  EpsilonSchedule epsilon(/*start=*/1.0, /*end=*/0.05, /*decay_episodes=*/30000);
  EXPECT_DOUBLE_EQ(epsilon.At(0), 1.0);
  EXPECT_DOUBLE_EQ(epsilon.At(15000), 1.0 + (0.05 - 1.0) * 0.5);
  EXPECT_DOUBLE_EQ(epsilon.At(7500), 1.0 + (0.05 - 1.0) * 0.25);
  EXPECT_DOUBLE_EQ(epsilon.At(30000), 0.05);
  EXPECT_DOUBLE_EQ(epsilon.At(60000), 0.05);
  // Equal steps in episodes give equal steps in epsilon.
  EXPECT_NEAR(epsilon.At(1000) - epsilon.At(0), epsilon.At(21000) - epsilon.At(20000), 1e-12);
}

TEST(EpsilonScheduleTest, ZeroDecayEpisodesMeansTheEndValueFromTheStart) {
  EpsilonSchedule epsilon(1.0, 0.2, 0);
  EXPECT_DOUBLE_EQ(epsilon.At(0), 0.2);
  EXPECT_DOUBLE_EQ(epsilon.At(5), 0.2);
}

TEST(EpsilonScheduleTest, ReadsTheExplorationConfig) {
  config::ExplorationConfig exploration;
  exploration.set_epsilon_start(0.9);
  exploration.set_epsilon_end(0.1);
  exploration.set_epsilon_decay_episodes(8);
  EpsilonSchedule epsilon(exploration);
  EXPECT_DOUBLE_EQ(epsilon.At(4), 0.5);
}

TEST(EpsilonScheduleTest, InversePowerIsOneOverTheEpisodeToTheOneOverP) {
  // p = 3: 1, 2^(-1/3), 3^(-1/3), ... counting the first episode as 1; 1000 episodes give 1000^(-1/3) = 0.1.
  EpsilonSchedule epsilon = EpsilonSchedule::InversePower(/*start=*/1.0, /*end=*/0.0, /*p=*/3.0);
  EXPECT_DOUBLE_EQ(epsilon.At(0), 1.0);
  EXPECT_NEAR(epsilon.At(1), 0.7937005259840998, 1e-15);
  EXPECT_NEAR(epsilon.At(7), 0.5, 1e-15);
  EXPECT_NEAR(epsilon.At(999), 0.1, 1e-15);
  for (int64_t e = 1; e < 2000; ++e) EXPECT_LT(epsilon.At(e), epsilon.At(e - 1)) << "episode " << e;
}

TEST(EpsilonScheduleTest, InversePowerIsHeldBetweenTheEndAndTheStart) {
  EpsilonSchedule epsilon = EpsilonSchedule::InversePower(/*start=*/0.5, /*end=*/0.05, /*p=*/5.0);
  EXPECT_DOUBLE_EQ(epsilon.At(0), 0.5);                // 1 clamped to the start
  EXPECT_NEAR(epsilon.At(31), 0.5, 1e-15);             // 32^(-1/5) = 0.5
  EXPECT_NEAR(epsilon.At(242), 0.33333333333, 1e-10);  // 243^(-1/5) = 1/3
  EXPECT_DOUBLE_EQ(epsilon.At(int64_t(1e12)), 0.05);   // 1e12^(-1/5) = 0.004, clamped to the end
}

TEST(EpsilonScheduleTest, ReadsTheInversePowerScheduleFromTheConfig) {
  config::ExplorationConfig exploration;
  exploration.set_epsilon_start(1.0);
  exploration.set_epsilon_end(0.0);
  exploration.set_epsilon_decay_episodes(8);  // not used by INVERSE_POWER
  exploration.set_epsilon_schedule(config::ExplorationConfig::INVERSE_POWER);
  exploration.set_inverse_power(2.0);
  EXPECT_NEAR(EpsilonSchedule(exploration).At(99), 0.1, 1e-15);
}

}  // namespace
}  // namespace rqf
